// Hertzian normal contact with the viscoelastic dashpot of Tsuji, Tanaka & Ishida (Powder
// Technol. 71, 239 (1992)), frictionless:
//   f_n = K delta^{3/2} + eta delta^{1/4} d(delta)/dt,   K = k_h sqrt(r_eff),
//   eta = alpha sqrt(m_eff K),   r_eff = r_i r_j / (r_i + r_j),  m_eff = m_i m_j / (m_i + m_j).
// k_h (material.hertz_stiffness, Pa) is (4/3) E* of Hertz theory (E* = E / 2(1 - nu^2) for two
// spheres of one material). In the variables x = delta / delta_0, tau = t v_0 / delta_0 with
// delta_0 = (m_eff v_0^2 / K)^{2/5}, a collision at impact speed v_0 obeys
//   x'' = -x^{3/2} - alpha x^{1/4} x',  x(0) = 0, x'(0) = 1,
// which does not contain v_0: the restitution coefficient e = -x'(tau_c) depends on alpha alone
// (that is why Tsuji chose delta^{1/4}), and the collision lasts t_c = tau_c(alpha) delta_0 / v_0
// ~ v_0^{-1/5}. alpha is found from material.hertz_restitution by solving that equation
// (hertz_alpha). As for the linear law the dashpot is not clamped at the end of a contact.
//
// The time step: a Hertz contact stiffens as it loads (d f / d delta = (3/2) K delta^{1/2}), so
// the collision time that sets dt is that of the stiffest contact the scene can reach, the
// contact linearised at the largest overlap delta_max = material.hertz_max_overlap x min(r_i,
// r_j): t_c = pi sqrt(m_ij / ((3/2) K delta_max^{1/2})). The instability check stops a run whose
// overlaps exceed that bound, so no contact of an accepted run is stiffer than the one dt was
// chosen for.
#pragma once
#include <cmath>
#include <numbers>

#include "granmix/laws/pair_data.hpp"
#include "granmix/material.hpp"

namespace granmix {

/// alpha of the Tsuji dashpot that gives restitution e in (0, 1] (1 -> 0), to a relative
/// accuracy of 1e-6 in e; memoised. Throws std::invalid_argument outside (0, 1].
double hertz_alpha(double e);

/// A Hertz-Tsuji collision in scaled variables (see above), integrated with RK4.
struct HertzCollision {
  double tau_c;  ///< duration, in units of delta_0 / v_0
  double e;      ///< restitution coefficient
  double x_max;  ///< largest overlap / delta_0
};
HertzCollision hertz_collision(double alpha);

struct HertzTsuji {
  static constexpr const char* name = "hertz";
  /// Near jamming the pressure grows as (nu - nu_c)^a with a = the force's power of delta.
  static constexpr double pressure_exponent = 1.5;
  static constexpr bool reads_pair_data = true;  ///< normal_force reads radii and masses
  double kh;           ///< Pa (material.hertz_stiffness)
  double alpha;        ///< dimensionless damping of the Tsuji dashpot (from material.hertz_restitution)
  double max_overlap;  ///< delta_max / min(r_i, r_j) (material.hertz_max_overlap)

  explicit HertzTsuji(const Material& m)
      : kh(m.hertz_stiffness), alpha(hertz_alpha(m.hertz_restitution)), max_overlap(m.hertz_max_overlap) {}
  HertzTsuji(double kh_, double alpha_, double max_overlap_) : kh(kh_), alpha(alpha_), max_overlap(max_overlap_) {}

  double normal_force(double delta, double vn, double inv_dist, const PairData& p) const {
    const double K = kh * std::sqrt(p.r_eff());
    const double sd = std::sqrt(delta);
    const double fe = K * delta * sd;
    if (alpha == 0.0) return fe;
    const double eta = alpha * std::sqrt(p.m_eff() * K) * std::sqrt(sd);
    return fe - eta * vn * inv_dist;
  }
  double elastic_force(double delta, double r_eff) const {
    return delta > 0 ? kh * std::sqrt(r_eff) * delta * std::sqrt(delta) : 0.0;
  }
  double stiffness(double delta, double r_eff) const {
    return delta > 0 ? 1.5 * kh * std::sqrt(r_eff) * std::sqrt(delta) : 0.0;
  }
  double potential(double delta, double r_eff) const {
    return delta > 0 ? 0.4 * kh * std::sqrt(r_eff) * delta * delta * std::sqrt(delta) : 0.0;
  }
  double contact_duration(double m_ij, double r_eff, double r_min) const {
    return std::numbers::pi * std::sqrt(m_ij / stiffness(max_overlap * r_min, r_eff));
  }
  double max_overlap_ratio() const { return max_overlap; }
  double reduced(double stress, double) const { return stress / kh; }
  HertzTsuji elastic_only() const { return {kh, 0.0, max_overlap}; }
};

}  // namespace granmix
