// Material parameters of the linear spring-dashpot model (spec.md "System").
#pragma once
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>

namespace granmix {

/// Both species share these parameters (paper, Table "parametertable").
struct Material {
  double density = 2000.0;             ///< rho, kg/m^3
  double stiffness = 5.0e8;            ///< k, kg/s^2 (normal spring)
  double viscosity = 1.0;              ///< gamma, kg/s (normal dashpot; a plain force coefficient)
  double background_viscosity = 0.1;   ///< gamma_b, kg/s (force -gamma_b v on every particle)

  double mass(double radius) const { return density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius; }

  static double reduced_mass(double mi, double mj) { return mi * mj / (mi + mj); }

  /// Contact duration t_c^ij = pi / sqrt(k/m_ij - (gamma/2m_ij)^2) (paper, section 2).
  double contact_duration(double mij) const {
    const double w2 = stiffness / mij - std::pow(viscosity / (2.0 * mij), 2);
    if (!(w2 > 0)) throw std::domain_error("material: overdamped contact (gamma^2 >= 4 k m_ij), t_c undefined");
    return std::numbers::pi / std::sqrt(w2);
  }
  /// Normal restitution coefficient e = exp(-gamma t_c / (2 m_ij)).
  double restitution(double mij) const { return std::exp(-viscosity * contact_duration(mij) / (2.0 * mij)); }

  /// Contact duration of two spheres of radii ri, rj.
  double contact_duration(double ri, double rj) const { return contact_duration(reduced_mass(mass(ri), mass(rj))); }

  /// Each parameter finite and of the right sign (a snapshot's material; a configuration's is
  /// checked against the ranges of config_keys()). Throws std::invalid_argument naming it.
  void validate() const {
    auto check = [](const char* name, double v, bool positive, const char* unit) {
      if (std::isfinite(v) && (positive ? v > 0 : v >= 0)) return;
      char buf[160];
      std::snprintf(buf, sizeof buf, "material: %s = %g %s: must be a finite number %s", name, v, unit,
                    positive ? "> 0" : ">= 0");
      throw std::invalid_argument(buf);
    };
    check("density", density, true, "kg/m^3");
    check("stiffness", stiffness, true, "kg/s^2");
    check("viscosity", viscosity, false, "kg/s");
    check("background_viscosity", background_viscosity, false, "kg/s");
  }
};

}  // namespace granmix
