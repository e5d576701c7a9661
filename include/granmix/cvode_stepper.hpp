// A CVODE adapter behind the Stepper interface, for reference solutions of small problems
// (docs/equilibrium.md). Code: src/equilibrium/cvode_stepper.cpp. SUNDIALS headers stay inside
// src/equilibrium/ (library granmix_sundials).
#pragma once
#include <memory>
#include <string>

#include "granmix/integrator.hpp"
#include "granmix/system.hpp"

namespace granmix {

struct CvodeOptions {
  /// "adams" (Adams-Moulton + fixed-point iteration: the default for this non-stiff problem)
  /// or "bdf" (BDF + Newton with matrix-free SPGMR and difference-quotient J v).
  std::string method = "adams";
  double rtol = 1e-10;
  /// Absolute tolerance of the position unknowns (m), which are displacements from the state
  /// at (re)initialisation; 0 = 1e-3 * rtol * r_min.
  double atol_position = 0.0;
  /// Absolute tolerance of the velocities (m/s); 0 = atol_position / t_c,min.
  double atol_velocity = 0.0;
  long max_internal_steps = 100'000'000;  ///< CVodeSetMaxNumSteps per step() call
  /// Locate every contact start and end (CVODE root finding on |d_ij| - r_i - r_j of the
  /// neighbour-list pairs) and restart the integrator there: the contact force has a jump
  /// (dashpot) or a kink (spring) at these instants, which a multistep method must not straddle.
  bool contact_events = true;
};

/// y = (x - x_ref, v) of all particles in input (id) order; the rate function writes the
/// positions (wrapped) and velocities into the System, calls System::compute_forces() and reads
/// the forces back by id (so spatial re-sorting inside compute_forces is harmless):
///   dx/dt = v + eps_dot . x (affine field of a deforming box),  dv/dt = F / m,
/// with L(t) = L(t0) exp(eps_dot (t - t0)), the same model as VelocityVerlet. The integrator
/// keeps its history between step() calls and re-initialises itself after reset(), when the
/// System's positions, velocities or time were changed from outside, or when N changes.
/// With contact_events, every contact start and end among the pairs of the neighbour list at
/// the start of a step() is located by root finding and the integrator restarts there.
class CvodeStepper final : public Stepper {
 public:
  explicit CvodeStepper(CvodeOptions opt = {});
  ~CvodeStepper() override;
  CvodeStepper(const CvodeStepper&) = delete;
  CvodeStepper& operator=(const CvodeStepper&) = delete;
  std::string name() const override;
  void step(System& sys, double dt) override;
  void reset() override;
  long internal_steps() const;   ///< CVODE steps since construction
  long rhs_evaluations() const;  ///< force evaluations since construction
  long contact_events() const;   ///< contact starts/ends located (restarts) since construction

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// "cvode" / "cvode-adams" or "cvode-bdf".
std::unique_ptr<Stepper> make_sundials_stepper(const std::string& name, CvodeOptions opt = {});

}  // namespace granmix
