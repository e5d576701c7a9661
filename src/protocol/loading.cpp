// Loading paths and pressure control (include/granmix/loading.hpp).
#include "granmix/loading.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "granmix/contact_law.hpp"
#include "granmix/number_text.hpp"
#include "granmix/overlaps.hpp"

namespace granmix {

Tensor3 elastic_stress(System& sys) {
  sys.neighbor_list().update(sys.box, sys.particles);
  Tensor3 s{};
  with_law(sys.contact_law(), [&](const auto& law) {
    for_each_overlap(sys, [&](const Overlap& o) {
      const double f_over_l = law.elastic_force(o.overlap, o.r_eff) / o.l;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) s[a][b] += f_over_l * o.d[a] * o.d[b];
    });
  });
  const double inv_v = 1.0 / sys.box.volume();
  for (auto& row : s)
    for (double& x : row) x *= inv_v;
  return s;
}

LoadingPath parse_loading_path(const std::string& name) {
  if (name == "isotropic") return LoadingPath::isotropic;
  if (name == "uniaxial") return LoadingPath::uniaxial;
  if (name == "pure-shear") return LoadingPath::pure_shear;
  throw std::invalid_argument("unknown loading path \"" + name + "\" (isotropic, uniaxial, pure-shear)");
}

const char* loading_path_name(LoadingPath p) {
  switch (p) {
    case LoadingPath::isotropic: return "isotropic";
    case LoadingPath::uniaxial: return "uniaxial";
    case LoadingPath::pure_shear: return "pure-shear";
  }
  return "?";
}

Vec3 loading_rate(LoadingPath path, double rate) {
  switch (path) {
    case LoadingPath::isotropic: return {-rate / 3.0, -rate / 3.0, -rate / 3.0};
    case LoadingPath::uniaxial: return {0.0, 0.0, -rate};
    case LoadingPath::pure_shear: return {rate, -rate, 0.0};
  }
  return {};
}

namespace {

StressStrainSample sample(System& sys, const Vec3& L0, double t0) {
  StressStrainSample s;
  const Vec3 L = sys.box.lengths();
  s.time = sys.time - t0;
  for (int k = 0; k < 3; ++k) s.strain[k] = std::log(L[k] / L0[k]);
  s.stress = elastic_stress(sys);
  s.pressure = (s.stress[0][0] + s.stress[1][1] + s.stress[2][2]) / 3.0;
  s.nu = sys.volume_fraction();
  s.kinetic_energy = sys.kinetic_energy();
  return s;
}

// The strain magnitude of the path's loaded axis (z for uniaxial, x for pure shear, the
// volumetric strain for isotropic).
double loaded_strain(LoadingPath path, const Vec3& e) {
  switch (path) {
    case LoadingPath::isotropic: return -(e.x + e.y + e.z);
    case LoadingPath::uniaxial: return -e.z;
    case LoadingPath::pure_shear: return e.x;
  }
  return 0.0;
}

}  // namespace

std::vector<StressStrainSample> load_along(Driver& d, LoadingPath path, double rate, double strain,
                                           double sample_every, const std::string& stage) {
  if (!(rate > 0) || !std::isfinite(rate)) throw std::invalid_argument("loading: the strain rate must be > 0, not " + gtext(rate));
  if (!(strain > 0) || !std::isfinite(strain)) throw std::invalid_argument("loading: the strain must be > 0, not " + gtext(strain));
  if (!(sample_every > 0)) throw std::invalid_argument("loading: the sampling interval must be > 0");
  System& sys = d.system();
  const Vec3 L0 = sys.box.lengths();
  const double t0 = sys.time;
  const Vec3 r = loading_rate(path, rate);
  std::vector<StressStrainSample> out{sample(sys, L0, t0)};
  while (true) {
    const double left = strain - loaded_strain(path, out.back().strain);
    if (left / rate > sample_every + d.dt()) {
      d.strain(r, sample_every, stage);
      out.push_back(sample(sys, L0, t0));
      continue;
    }
    // the last interval: land exactly on the target strain (round(duration / dt) steps and the
    // exponentials leave a rounding), as deform_to lands on its volume fraction
    if (left > 0) d.strain(r, left / rate, stage);
    const Vec3 L = sys.box.lengths();
    Vec3 s;
    for (int k = 0; k < 3; ++k) s[k] = L0[k] * std::exp(r[k] / rate * strain) / L[k];  // r_k / rate: 0, +-1, -1/3
    sys.scale_box(s);
    out.push_back(sample(sys, L0, t0));
    break;
  }
  return out;
}

PressureResult relax_to_pressure(Driver& d, const PressureControl& c, const std::function<void(System&)>& relax,
                                 const std::string& stage) {
  if (!(c.target > 0) || !std::isfinite(c.target))
    throw std::invalid_argument("pressure control: the target pressure must be > 0 Pa, not " + gtext(c.target));
  if (!(c.rate > 0) || !std::isfinite(c.rate))
    throw std::invalid_argument("pressure control: the strain rate must be > 0, not " + gtext(c.rate));
  System& sys = d.system();
  PressureResult res;
  auto measure = [&] {
    relax(sys);
    const Tensor3 s = elastic_stress(sys);
    const double p = (s[0][0] + s[1][1] + s[2][2]) / 3.0;
    res.history.emplace_back(sys.volume_fraction(), p);
    res.pressure = p;
    res.nu = sys.volume_fraction();
    return p;
  };
  double p = measure();
  double nu_prev = 0.0, p_prev = 0.0;
  bool have_prev = false;
  while (std::abs(p - c.target) > c.tolerance * c.target) {
    if (res.iterations >= c.max_iterations) return res;
    const double nu = res.nu;
    double dnu;
    // secant on P(nu) once two relaxed states bracket or at least differ in P; a probe first,
    // and a full step up while the packing has no pressure (below jamming P(nu) is flat at 0)
    if (have_prev && p != p_prev && p > 0 && p_prev > 0) dnu = (c.target - p) * (nu - nu_prev) / (p - p_prev);
    else if (p <= 0) dnu = c.max_dnu;
    else dnu = p < c.target ? c.probe_dnu : -c.probe_dnu;
    dnu = std::clamp(dnu, -c.max_dnu, c.max_dnu);
    nu_prev = nu;
    p_prev = p;
    have_prev = true;
    const double nu_next = nu + dnu;
    if (!(nu_next > 0 && nu_next < 1))
      throw std::runtime_error("pressure control: the next volume fraction " + gtext(nu_next) +
                               " is outside (0, 1); the target " + gtext(c.target) + " Pa is out of reach");
    d.deform_to(nu_next, c.rate, stage);
    ++res.iterations;
    p = measure();
  }
  res.converged = true;
  return res;
}

}  // namespace granmix
