// FIRE energy minimisation (Bitzek, Koskinen, Gaehler, Moseler, Gumbsch, PRL 97, 170201 (2006))
// of the elastic energy of a System in its fixed box (docs/equilibrium.md).
#pragma once
#include <cstdint>
#include <functional>

#include "granmix/system.hpp"

namespace granmix {

struct FireOptions {
  /// Stop when max_i |F_i| / <|f_c|> (elastic forces, all particles) is below this.
  double residual_tol = 1e-6;
  std::int64_t max_steps = 2'000'000;
  /// Give every particle the mass of the heaviest one in the MD part (the minimum does not
  /// depend on the masses; the fines then no longer limit the step). false = the System's
  /// masses, mass scaling included.
  bool uniform_mass = true;
  /// Initial MD time step (s); 0 = t_c / 50 of the masses used (System::default_time_step()
  /// without uniform_mass).
  double dt0 = 0.0;
  double dt_max_factor = 10.0;  ///< dt_max = dt_max_factor * dt0
  int n_min = 5;                ///< steps with P > 0 before dt may grow
  double f_inc = 1.1;
  double f_dec = 0.5;
  double alpha_start = 0.1;
  double f_alpha = 0.99;
  /// Stop (unjammed = true, converged = false) when the mean overlap <delta> of the contacts
  /// falls below this fraction of the smallest radius, or when no contact is left: below
  /// jamming the energy decays to zero and a relative force criterion can never be met.
  double unjammed_overlap = 1e-7;
  /// Recompute <|f_c|> (an extra pass over the pairs) every this many steps, and always
  /// before declaring convergence.
  int mean_force_every = 50;
  /// Called every `observe_every` steps (0 = never) with (step, residual).
  std::function<void(std::int64_t, double)> observer;
  int observe_every = 0;
};

struct FireResult {
  bool converged = false;
  bool unjammed = false;         ///< stopped because the packing lost its overlaps (below jamming)
  std::int64_t steps = 0;        ///< force evaluations after the first
  std::int64_t restarts = 0;     ///< steps with P = F.v <= 0 (velocities zeroed)
  double residual = 0.0;         ///< final max |F_i| / <|f_c|>
  double max_force = 0.0;        ///< N, final max |F_i|
  double mean_force = 0.0;       ///< N, final <|f_c|> over contacts with overlap > 0
  double potential = 0.0;        ///< J, final elastic energy
  double final_dt = 0.0;         ///< s
  /// eps_mach L_max / <delta>: the smallest residual that absolute coordinates can resolve
  /// (positions carry ~eps_mach L); a residual_tol near or below it cannot be reached.
  double precision_floor = 0.0;
  double seconds = 0.0;          ///< wall time
};

/// Relaxes `sys` at fixed box to a minimum of the elastic energy. FIRE is a minimiser, not
/// dynamics: forces are evaluated with gamma = gamma_b = 0 and the box strain rate zero (the
/// System's material and rate are restored on return, also on an exception). The MD part uses
/// the heaviest particle's mass for all (uniform_mass) or the System's masses. On return velocities are zero, forces are the
/// elastic forces of the final state, and sys.time / sys.step are unchanged.
FireResult fire_relax(System& sys, const FireOptions& opt = {});

struct ForceResidual {
  double max_force = 0.0;   ///< N, max_i |F_i| (elastic forces)
  double mean_force = 0.0;  ///< N, <|f_c|> = k <delta> over contacts with overlap > 0
  std::size_t contacts = 0;
  double ratio() const { return mean_force > 0 ? max_force / mean_force : 0.0; }
};

/// Evaluates the elastic forces (gamma = gamma_b = 0, velocities ignored) and returns
/// max |F_i| and <|f_c|> over all particles and contacts. Leaves those elastic forces in
/// sys.particles.force (call compute_forces() afterwards for the full forces).
ForceResidual elastic_force_residual(System& sys);

}  // namespace granmix
