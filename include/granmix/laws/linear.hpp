// Linear normal spring-dashpot, frictionless (the paper's law, section 2):
//   f_n = k delta + gamma d(delta)/dt
// along the contact normal. No clamp of attractive dashpot forces at the end of a contact, as
// in MercuryDPM and LAMMPS' granular hooke: that keeps e = exp(-gamma t_c / 2 m_ij) exact.
// Collision time t_c = pi / sqrt(k/m_ij - (gamma/2m_ij)^2), independent of the impact speed.
#pragma once
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "granmix/laws/pair_data.hpp"
#include "granmix/material.hpp"

namespace granmix {

struct LinearSpringDashpot {
  static constexpr const char* name = "linear";
  /// Near jamming the pressure grows as (nu - nu_c)^a with a = the force's power of delta.
  static constexpr double pressure_exponent = 1.0;
  static constexpr bool reads_pair_data = false;  ///< normal_force ignores its PairData
  double k;      ///< kg/s^2 (material.stiffness)
  double gamma;  ///< kg/s (material.viscosity)

  explicit LinearSpringDashpot(const Material& m) : k(m.stiffness), gamma(m.viscosity) {}
  LinearSpringDashpot(double k_, double gamma_) : k(k_), gamma(gamma_) {}

  // k delta - gamma (v_rel . d) / |d|: the expression (and rounding) of the force loop before
  // the law became an interface, so the linear law's results stay bit for bit.
  double normal_force(double delta, double vn, double inv_dist, const PairData&) const {
    return k * delta - gamma * vn * inv_dist;
  }
  double elastic_force(double delta, double = 0.0) const { return k * delta; }
  double stiffness(double = 0.0, double = 0.0) const { return k; }
  double potential(double delta, double = 0.0) const { return 0.5 * k * delta * delta; }
  double contact_duration(double m_ij, double = 0.0, double = 0.0) const {
    const double w2 = k / m_ij - std::pow(gamma / (2.0 * m_ij), 2);
    if (!(w2 > 0)) throw std::domain_error("material: overdamped contact (gamma^2 >= 4 k m_ij), t_c undefined");
    return std::numbers::pi / std::sqrt(w2);
  }
  double restitution(double m_ij) const { return std::exp(-gamma * contact_duration(m_ij) / (2.0 * m_ij)); }
  double max_overlap_ratio() const { return 0.5; }
  double reduced(double stress, double r) const { return 2.0 * r * stress / k; }
  LinearSpringDashpot elastic_only() const { return {k, 0.0}; }
};

}  // namespace granmix
