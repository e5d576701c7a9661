// Material checks and the law-aware contact duration.
#include "granmix/material.hpp"

#include <algorithm>

#include "granmix/contact_law.hpp"
#include "granmix/number_text.hpp"

namespace granmix {

double Material::contact_duration(double ri, double rj) const {
  const double mij = reduced_mass(mass(ri), mass(rj));
  return with_law(make_contact_law(*this), [&](const auto& law) {
    return law.contact_duration(mij, effective_radius(ri, rj), std::min(ri, rj));
  });
}

void Material::validate() const {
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
  check("friction", friction, false, "");
  check("tangential_stiffness", tangential_stiffness, true, "");
  check("tangential_viscosity", tangential_viscosity, false, "kg/s");
  const auto names = contact_law_names();
  if (std::find(names.begin(), names.end(), law) == names.end()) (void)make_contact_law(*this);  // throws, naming it
  if (frictional() && law != LinearSpringDashpot::name)
    throw std::invalid_argument("material: friction = " + gtext(friction) + " needs law = \"linear\" (law = \"" + law +
                                "\" has no tangential spring)");
  if (law == HertzTsuji::name) {
    check("hertz_stiffness", hertz_stiffness, true, "Pa");
    check("hertz_max_overlap", hertz_max_overlap, true, "");
    if (!(hertz_restitution > 0 && hertz_restitution <= 1))
      throw std::invalid_argument("material: hertz_restitution = " + gtext(hertz_restitution) + ": must be in (0, 1]");
    if (!(hertz_max_overlap < 1))
      throw std::invalid_argument("material: hertz_max_overlap = " + gtext(hertz_max_overlap) + ": must be < 1");
  }
}

}  // namespace granmix
