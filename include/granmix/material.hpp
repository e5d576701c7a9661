// Material parameters of the linear spring-dashpot model (spec.md "System").
#pragma once
#include <cmath>
#include <numbers>
#include <stdexcept>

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

  void validate() const {
    if (!(density > 0) || !std::isfinite(density)) throw std::invalid_argument("material: density must be > 0");
    if (!(stiffness > 0) || !std::isfinite(stiffness)) throw std::invalid_argument("material: stiffness must be > 0");
    if (!(viscosity >= 0) || !std::isfinite(viscosity)) throw std::invalid_argument("material: viscosity must be >= 0");
    if (!(background_viscosity >= 0) || !std::isfinite(background_viscosity))
      throw std::invalid_argument("material: background_viscosity must be >= 0");
  }
};

}  // namespace granmix
