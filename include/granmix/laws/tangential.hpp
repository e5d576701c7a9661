// Tangential contact force with history: a linear spring on the integrated tangential
// displacement, an optional dashpot, and Coulomb's limit (Cundall and Strack 1979, in the form
// of Luding 2008, Granular Matter 10:235, "Cohesive, frictional powders", section 2.3):
//
//   xi <- xi - n (n . xi)                 the spring rotated into the current tangent plane
//   xi <- xi + u_t dt                     u_t: tangential relative velocity at the contact point
//   f_t = -k_t xi - gamma_t u_t
//   if |f_t| > mu f_n:  f_t <- mu f_n f_t / |f_t|,  xi <- -(f_t + gamma_t u_t) / k_t   (sliding)
//
// with u = v_i - v_j - (a_i w_i + a_j w_j) x n, u_t = u - n (n . u), n = (x_i - x_j) / |x_i - x_j|,
// and Luding's lever arms a_i = r_i - delta/2 (the contact point halves the overlap); f_t acts
// on i (-f_t on j) at the contact point, the torques are -a_i n x f_t on i and -a_j n x f_t on
// j. Since a_i + a_j = |x_i - x_j|, the pair's torques and forces conserve the total angular
// momentum (orbital + spin) exactly. The frictional force loop (src/core/friction_loop.cpp)
// evaluates these steps inline, with the parameters below. A contact whose normal force is not repulsive (f_n <= 0, the dashpot at the
// end of a collision) carries no tangential force. Used with the linear normal law only.
#pragma once
#include <cmath>
#include <numbers>

#include "granmix/material.hpp"
#include "granmix/vec3.hpp"

namespace granmix {

struct CoulombTangential {
  double mu;       ///< material.friction
  double kt;       ///< N/m, material.tangential_stiffness * material.stiffness
  double gamma_t;  ///< kg/s, material.tangential_viscosity

  explicit CoulombTangential(const Material& m)
      : mu(m.friction), kt(m.tangential_stiffness * m.stiffness), gamma_t(m.tangential_viscosity) {}
  CoulombTangential(double mu_, double kt_, double gamma_t_) : mu(mu_), kt(kt_), gamma_t(gamma_t_) {}

  /// J, elastic energy of the spring.
  double potential(const Vec3& xi) const { return 0.5 * kt * norm2(xi); }
  /// The shortest period of the tangential mode of two solid spheres of reduced mass m_ij:
  /// the contact point's relative motion has the effective mass (2/7) m_ij (translation and
  /// rotation, I = (2/5) m r^2), so t_t = pi sqrt(2 m_ij / (7 k_t)); equal to the undamped
  /// normal t_c for k_t / k = 2/7.
  double contact_duration(double m_ij) const { return std::numbers::pi * std::sqrt(2.0 * m_ij / (7.0 * kt)); }
};

}  // namespace granmix
