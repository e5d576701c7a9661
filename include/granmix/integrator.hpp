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
  /// The same step for a caller that steps again right away and reads nothing in between: the
  /// stepper may leave the velocities mid-step (velocity Verlet keeps its last half kick for
  /// the next step's pass). Positions, forces, the box and the time are those of step(). The
  /// next step() or step_and_continue() completes it; sync() completes it on its own.
  virtual void step_and_continue(System& sys, double dt) { step(sys, dt); }
  /// Completes a step left open by step_and_continue() (no-op otherwise).
  virtual void sync(System&) {}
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
  void step(System& sys, double dt) override { advance(sys, dt, false); }
  /// Leaves the final half kick pending: the next step applies it in its own pass over the
  /// particles (one pass less per step; the same arithmetic, so the same trajectory bit for bit).
  void step_and_continue(System& sys, double dt) override { advance(sys, dt, true); }
  void sync(System& sys) override;
  /// Throws std::logic_error while a half kick is pending (sync() first).
  void reset() override;

 private:
  void advance(System& sys, double dt, bool leave_kick);
  bool have_forces_ = false;
  bool kick_pending_ = false;
  double pending_h_ = 0.0;  // dt/2 of the step whose final kick is pending
  std::vector<Vec3> vpred_;  // predicted v(t+dt) at which the forces are evaluated
  std::vector<Vec3> wpred_;  // predicted angular velocity w(t+dt) (frictional systems)
};

std::unique_ptr<Stepper> make_stepper(const std::string& name);

}  // namespace granmix
