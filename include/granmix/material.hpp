// Material parameters: both species share them (paper, Table "parametertable"). The contact
// law (granmix/contact_law.hpp) is chosen by `law` and reads its own parameters from here.
#pragma once
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>

namespace granmix {

struct Material {
  double density = 2000.0;             ///< rho, kg/m^3
  std::string law = "linear";          ///< contact law: "linear" or "hertz" (contact_law.hpp)
  double stiffness = 5.0e8;            ///< k, kg/s^2 (linear law: normal spring)
  double viscosity = 1.0;              ///< gamma, kg/s (linear law: normal dashpot; a plain force coefficient)
  double hertz_stiffness = 1.0e13;     ///< k_h, Pa (Hertz law: f = k_h sqrt(r_eff) delta^{3/2}; (4/3) E*)
  double hertz_restitution = 0.98;     ///< e (Hertz law: constant restitution of the Tsuji dashpot)
  double hertz_max_overlap = 0.2;     ///< Hertz law: delta_max / min(r_i, r_j), sets dt and the instability bound
  double background_viscosity = 0.1;   ///< gamma_b, kg/s (force -gamma_b v on every particle)
  /// Coulomb friction mu: |f_t| <= mu f_n (laws/tangential.hpp). 0 (the paper's) models no
  /// tangential force and no rotation at all: the frictionless engine.
  double friction = 0.0;
  double tangential_stiffness = 2.0 / 7.0;  ///< k_t / k of the tangential spring (linear law)
  double tangential_viscosity = 0.0;        ///< gamma_t, kg/s, tangential dashpot

  /// True when contacts carry tangential forces (and particles rotate).
  bool frictional() const { return friction > 0; }

  double mass(double radius) const { return density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius; }

  static double reduced_mass(double mi, double mj) { return mi * mj / (mi + mj); }

  /// The linear law's contact duration t_c^ij = pi / sqrt(k/m_ij - (gamma/2m_ij)^2) (paper,
  /// section 2), whatever `law` says.
  double contact_duration(double mij) const {
    const double w2 = stiffness / mij - std::pow(viscosity / (2.0 * mij), 2);
    if (!(w2 > 0)) throw std::domain_error("material: overdamped contact (gamma^2 >= 4 k m_ij), t_c undefined");
    return std::numbers::pi / std::sqrt(w2);
  }
  /// The linear law's normal restitution coefficient e = exp(-gamma t_c / (2 m_ij)).
  double restitution(double mij) const { return std::exp(-viscosity * contact_duration(mij) / (2.0 * mij)); }

  /// Contact duration of two spheres of radii ri, rj (density masses) by `law`: the shortest
  /// collision the pair can have (linear: the only one; Hertz: at its largest overlap).
  double contact_duration(double ri, double rj) const;

  /// Each parameter finite and of the right sign, and `law` a registered law (a snapshot's
  /// material; a configuration's is checked against the ranges of config_keys()). Throws
  /// std::invalid_argument naming it.
  void validate() const;

  bool operator==(const Material&) const = default;
};

}  // namespace granmix
