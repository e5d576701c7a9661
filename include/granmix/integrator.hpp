// Time steppers behind one ODE-style interface: the state is (x, v, box, t) held by System,
// the rate function is System::compute_forces (dx/dt = v, dv/dt = F/m), and a stepper
// advances the state by dt. Other integrators (e.g. SUNDIALS adapters) plug in here.
#pragma once
#include <memory>
#include <string>

#include "granmix/system.hpp"

namespace granmix {

class Stepper {
 public:
  virtual ~Stepper() = default;
  virtual std::string name() const = 0;
  /// Advances the system by one step of size dt (s).
  virtual void step(System& sys, double dt) = 0;
  /// Forgets cached forces (call after the state was changed from outside).
  virtual void reset() {}
};

/// Velocity Verlet (kick-drift-kick). The box deforms with its strain rate during the drift:
/// L_k and every x_k scale by exp(rate_k dt) (affine remap). Forces that depend on velocity
/// (dashpot, background damping) see the predicted end-of-step velocity
/// v(t+dt/2) + (dt/2) a(t), which keeps the restitution second order in dt.
class VelocityVerlet final : public Stepper {
 public:
  std::string name() const override { return "velocity-verlet"; }
  void step(System& sys, double dt) override;
  void reset() override { have_forces_ = false; }

 private:
  bool have_forces_ = false;
  std::vector<Vec3> vpred_;  // predicted v(t+dt) at which the forces are evaluated
};

std::unique_ptr<Stepper> make_stepper(const std::string& name);

}  // namespace granmix
