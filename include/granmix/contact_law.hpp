// Contact laws as small evaluator classes (HOOMD-blue style): a parameter struct and one
// evaluation from the pair geometry. The generic force loop (granmix/system.hpp) takes the
// law as a template parameter, so a new law touches one header and the hot loop stays inlined.
#pragma once
#include "granmix/material.hpp"

namespace granmix {

/// Linear normal spring-dashpot, frictionless: f_n = k delta + gamma d(delta)/dt along the
/// contact normal (paper section 2; spec.md "System"). No clamp of attractive dashpot forces at
/// the end of a contact, as in MercuryDPM and LAMMPS' granular hooke: that keeps
/// e = exp(-gamma t_c / 2 m_ij) exact.
struct LinearSpringDashpot {
  struct Params {
    double k;      ///< kg/s^2
    double gamma;  ///< kg/s
  };
  Params p;
  explicit LinearSpringDashpot(const Material& m) : p{m.stiffness, m.viscosity} {}
  /// Normal force (N, > 0 repulsive) for overlap delta > 0 (m) and overlap rate (m/s).
  double normal_force(double delta, double delta_dot) const { return p.k * delta + p.gamma * delta_dot; }
  /// Elastic energy stored in the contact (J).
  double potential(double delta) const { return 0.5 * p.k * delta * delta; }
  /// d f / d delta for the linear-response stiffness.
  double stiffness() const { return p.k; }
};

}  // namespace granmix
