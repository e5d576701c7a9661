// The normal contact law: one interface, every law registered once.
//
// A law is a small value type (HOOMD-blue's evaluator style) with these members, all inline:
//
//   static constexpr const char* name;                       // material.law value
//   static constexpr double pressure_exponent;  // p ~ (nu - nu_c)^a near jamming (f ~ delta^a)
//   static constexpr bool reads_pair_data;      // normal_force reads PairData (else not loaded)
//   double normal_force(double delta, double vn, double inv_dist, const PairData& p) const;
//       total normal force (N, > 0 repulsive) of a touching pair: overlap delta > 0 (m),
//       vn = v_rel . d (m^2/s, d = x_i - x_j, |d| = 1 / inv_dist), so the overlap rate is
//       d(delta)/dt = -vn * inv_dist. The force loop (System) calls only this.
//   double elastic_force(double delta, double r_eff) const;  // N, the dashpot-free part
//   double stiffness(double delta, double r_eff) const;      // d elastic_force / d delta, N/m
//   double potential(double delta, double r_eff) const;      // J, integral of elastic_force
//   double contact_duration(double m_ij, double r_eff, double r_min) const;
//       s, the shortest collision of a pair of reduced mass m_ij the scene can reach (sets dt)
//   double max_overlap_ratio() const;   // delta / min(r_i, r_j) beyond which a state is unstable
//   double reduced(double stress, double r) const;
//       a stress (Pa) made dimensionless, as p_n and K are reported: linear 2 r stress / k
//       (the paper's p_n = 2 r_A P / k, K = (2 r_A / k) K'), Hertz stress / k_h
//   Law elastic_only() const;           // the same law without its dashpot (statics, FIRE)
//
// Relaxation, statics, linear response, the KINSOL certificate and the bulk modulus call the
// elastic part through this interface; the force loop takes the law as a template parameter by
// value (std::visit once per force evaluation), so the hot loop is compiled once per law.
//
// Adding a law: a header in include/granmix/laws/ with the members above and a constructor
// from Material, and its type in ContactLaw below (the one registration line). material.law
// names it; snapshots record it.
#pragma once
#include <string>
#include <variant>
#include <vector>

#include "granmix/laws/hertz.hpp"
#include "granmix/laws/linear.hpp"
#include "granmix/material.hpp"

namespace granmix {

/// Every registered law (the registration line).
using ContactLaw = std::variant<LinearSpringDashpot, HertzTsuji>;

/// The law `material.law` names, with its parameters from `material`. Throws
/// std::invalid_argument for a name no law registers.
ContactLaw make_contact_law(const Material& material);

/// The names of the registered laws, in ContactLaw's order.
std::vector<std::string> contact_law_names();

/// The law without its dashpot.
inline ContactLaw elastic_only(const ContactLaw& law) {
  return std::visit([](const auto& l) -> ContactLaw { return l.elastic_only(); }, law);
}

/// Calls f(law) with the concrete law type (for loops over contacts outside the force loop).
template <class F>
decltype(auto) with_law(const ContactLaw& law, F&& f) {
  return std::visit(std::forward<F>(f), law);
}

}  // namespace granmix
