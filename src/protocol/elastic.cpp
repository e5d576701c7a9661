// The elastic tensor of a relaxed state by small strain perturbations of the periodic box,
// relaxed again (as the paper's perturbation K, bulk_modulus.cpp), beside the linear-response
// tensor (linear_elastic_tensor). The box deforms only along its axes, so the perturbations
// give the normal block C_ab, a, b <= 3 (uniaxial steps), K (a volumetric step) and the
// pure-shear modulus in the box frame (e_aa = +e, e_bb = -e); C44..C66 need a sheared box.
#include <chrono>
#include <cmath>
#include <numbers>

#include "granmix/linear_response.hpp"
#include "granmix/overlaps.hpp"
#include "granmix/run.hpp"
#include "elastic.hpp"
#include "stages.hpp"

using nlohmann::json;

namespace granmix {
namespace {

/// The diagonal of the elastic stress sigma_aa = (1/V) sum f l n_a n_a over every overlapping
/// pair (rattlers included; compressive positive), Pa.
std::array<double, 3> elastic_stress_diagonal(System& sys) {
  sys.neighbor_list().update(sys.box, sys.particles);
  std::array<double, 3> s{0, 0, 0};
  with_law(sys.contact_law(), [&](const auto& law) {
    for_each_overlap(sys, [&](const Overlap& o) {
      const double g = law.elastic_force(o.overlap, o.r_eff) / o.l;  // f l n_a n_a = (f / l) d_a d_a
      for (int a = 0; a < 3; ++a) s[a] += g * o.d[a] * o.d[a];
    });
  });
  for (auto& x : s) x /= sys.box.volume();
  return s;
}

struct Step {
  std::array<double, 3> dsigma{};  ///< Pa, change of the diagonal stress
  bool converged = false;
  json relax;
};

/// The relaxed state strained by linear strains `eps` along the axes, relaxed again.
Step strained(const Stages& st, const Snapshot& relaxed, const std::array<double, 3>& sigma0,
              const std::array<double, 3>& eps, const std::string& tag) {
  System sys = st.make_system(relaxed);
  sys.scale_box({1.0 + eps[0], 1.0 + eps[1], 1.0 + eps[2]});
  Driver d = st.make_driver(sys);
  double nr = 0;
  const RelaxResult r = st.relax(d, tag, nr);
  Step out;
  const auto s1 = elastic_stress_diagonal(sys);
  for (int a = 0; a < 3; ++a) out.dsigma[a] = s1[a] - sigma0[a];
  out.converged = r.converged;
  out.relax = relax_json(r, st.tc_aa, nr);
  return out;
}

}  // namespace

json elastic_perturbation(const RunConfig& cfg, const Snapshot& relaxed, double strain) {
  if (!(strain > 0) || !(strain < 0.01)) throw std::invalid_argument("elastic perturbation: strain must be in (0, 0.01)");
  const auto t0 = std::chrono::steady_clock::now();
  const Stages st(cfg);
  System sys0 = st.make_system(relaxed);
  sys0.compute_forces();
  const auto sigma0 = elastic_stress_diagonal(sys0);
  const double e = strain;
  bool ok = true;
  json relax = json::object();
  // uniaxial compression -e along each axis: column b of the normal block,
  // C_ab = d sigma_a / e (compressive stress per compressive strain)
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Constant(NAN);
  const char* axis = "xyz";
  for (int b = 0; b < 3; ++b) {
    std::array<double, 3> eps{0, 0, 0};
    eps[b] = -e;
    const Step s = strained(st, relaxed, sigma0, eps, std::string("uniaxial ") + axis[b]);
    for (int a = 0; a < 3; ++a) C(a, b) = s.dsigma[a] / e;
    ok = ok && s.converged;
    relax[std::string("uniaxial_") + axis[b]] = s.relax;
  }
  // volumetric compression -e/3 per axis (volumetric strain -e): K = d p / e
  const Step v = strained(st, relaxed, sigma0, {-e / 3, -e / 3, -e / 3}, "volumetric");
  ok = ok && v.converged;
  relax["volumetric"] = v.relax;
  const double K_vol = (v.dsigma[0] + v.dsigma[1] + v.dsigma[2]) / 3.0 / e;
  // pure shear e_aa = +e/2, e_bb = -e/2 in the planes yz, xz, xy: G = -(d sigma_a - d sigma_b) / (2 e)
  json G_planes = json::object();
  double G_sum = 0.0;
  const char* plane[3] = {"yz", "xz", "xy"};
  for (int p = 0; p < 3; ++p) {
    const int a = kVoigtPair[p + 3][0], b = kVoigtPair[p + 3][1];
    std::array<double, 3> eps{0, 0, 0};
    eps[a] = e / 2;
    eps[b] = -e / 2;
    const Step s = strained(st, relaxed, sigma0, eps, std::string("pure shear ") + plane[p]);
    const double G = -(s.dsigma[a] - s.dsigma[b]) / (2.0 * e);
    G_planes[plane[p]] = G;
    G_sum += G;
    ok = ok && s.converged;
    relax[std::string("pure_shear_") + plane[p]] = s.relax;
  }
  json out;
  json block = json::array();
  for (int a = 0; a < 3; ++a) block.push_back({C(a, 0), C(a, 1), C(a, 2)});
  double diag = 0, off = 0, sum = 0;
  for (int a = 0; a < 3; ++a) {
    diag += C(a, a);
    for (int b = 0; b < 3; ++b) {
      sum += C(a, b);
      if (b != a) off += 0.5 * C(a, b);
    }
  }
  out["C_normal"] = block;                          // Pa, C_ab for a, b in xx, yy, zz
  out["K_uniaxial"] = sum / 9.0;                    // Pa, K from the uniaxial steps
  out["K_volumetric"] = K_vol;                      // Pa, K from the volumetric step
  out["G_pure_shear_uniaxial"] = (diag - off) / 6.0;  // Pa, the pure-shear G of the normal block
  out["G_pure_shear"] = G_sum / 3.0;                // Pa, mean over the three planes of the pure-shear steps
  out["G_pure_shear_planes"] = G_planes;
  out["strain"] = e;
  out["relax"] = relax;
  out["ok"] = ok;
  if (!ok) out["message"] = "a relaxation after a perturbation did not converge";
  out["seconds"] = seconds_since(t0);
  return out;
}

json elastic_tensor_columns(const Stages& st, const Snapshot& relaxed) {
  const auto t0 = std::chrono::steady_clock::now();
  json out;
  try {
    LinearResponseOptions lo;
    lo.detector = st.cfg.protocol.detector;
    const ElasticTensor E = linear_elastic_tensor(relaxed, lo);
    const double rA = reference_radius_A(relaxed.radius, relaxed.species);
    const ContactLaw law = make_contact_law(relaxed.material);
    const bool ok = E.ok && E.C.allFinite();
    auto reduced = [&](double x) {
      return ok ? json(with_law(law, [&](const auto& l) { return l.reduced(x, rA); })) : json(nullptr);
    };
    out["G"] = reduced(E.G);
    out["G_pure_shear"] = reduced(E.G_pure_shear);
    for (int a = 0; a < 6; ++a)
      for (int b = a; b < 6; ++b) {
        const char name[4] = {'C', char('1' + a), char('1' + b), '\0'};
        out[name] = reduced(E.C(a, b));
      }
    out["elastic_anisotropy"] = ok ? json(E.anisotropy) : json(nullptr);
    out["elastic_zener"] = ok && std::isfinite(E.zener) ? json(E.zener) : json(nullptr);
    out["elastic_ok"] = ok;
    if (!ok) out["elastic_error"] = E.message.empty() ? std::string("the tensor is not finite") : E.message;
  } catch (const std::exception& e) {
    out["elastic_ok"] = false;
    out["elastic_error"] = e.what();
  }
  out["elastic_seconds"] = seconds_since(t0);
  return out;
}


namespace {
/// Non-finite numbers become null, at any depth (JSON numbers must be finite).
void finite_or_null(json& j) {
  if (j.is_number_float() && !std::isfinite(j.get<double>())) j = nullptr;
  else if (j.is_structured())
    for (auto& v : j) finite_or_null(v);
}
}  // namespace

json elastic_report(const RunConfig& cfg, const Snapshot& s, const std::string& method, double strain_in,
                  const std::string& solver) {
  if (method != "linear" && method != "perturbation" && method != "both")
    throw std::invalid_argument("elastic: method must be linear | perturbation | both, not '" + method + "'");
  double solid = 0.0;
  for (double r : s.radius) solid += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double nu = solid / s.box.volume();
  const double rA = reference_radius_A(s.radius, s.species);
  json out;
  out["particles"] = s.size();
  out["nu"] = nu;
  out["method"] = method;
  std::string bad;
  if (method != "perturbation") {
    LinearResponseOptions lo;
    lo.solver = solver;
    lo.detector = cfg.protocol.detector;
    const ElasticTensor E = linear_elastic_tensor(s, lo);
    json lin = elastic_tensor_json(E, s.material, rA);
    if (!lin["ok"].get<bool>()) bad += "linear: " + lin["message"].get<std::string>();
    // the state and the tensor at the top level: C, K, G, anisotropy (Pa unless named reduced)
    for (const char* k : {"C", "K", "G", "G_pure_shear", "G_simple_shear", "anisotropy", "zener", "P", "p_n",
                          "K_reduced", "G_reduced"})
      out[k] = lin[k];
    out["p"] = lin["P"];
    out["linear"] = lin;
  }
  if (method != "linear") {
    const double strain = strain_in > 0 ? strain_in : cfg.protocol.dnu / nu;
    json pert = elastic_perturbation(cfg, s, strain);
    const bool linear_ok = bad.empty();
    if (!pert["ok"].get<bool>()) bad += (bad.empty() ? "" : "; ") + std::string("perturbation: ") + pert["message"].get<std::string>();
    if (method == "perturbation") {
      out["K"] = pert["K_volumetric"];
      out["G_pure_shear"] = pert["G_pure_shear"];
    } else if (linear_ok) {  // the differences to the linear response
      auto rel = [&](const json& a, const json& b) -> json {
        if (!a.is_number() || !b.is_number() || b.get<double>() == 0.0) return nullptr;
        return a.get<double>() / b.get<double>() - 1.0;
      };
      out["K_perturbation_rel_difference"] = rel(pert["K_volumetric"], out["K"]);
      out["G_pure_shear_perturbation_rel_difference"] = rel(pert["G_pure_shear"], out["G_pure_shear"]);
      double dmax = 0.0, cmax = 0.0;  // normal block: largest difference over the largest entry
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          dmax = std::max(dmax, std::abs(pert["C_normal"][a][b].get<double>() - out["C"][a][b].get<double>()));
          cmax = std::max(cmax, std::abs(out["C"][a][b].get<double>()));
        }
      out["C_normal_max_rel_difference"] = cmax > 0 ? json(dmax / cmax) : json(nullptr);
    }
    out["perturbation"] = pert;
  }
  if (!out.contains("p")) {  // the state's pressure when only the perturbation ran
    LinearResponseOptions lo;
    lo.detector = cfg.protocol.detector;
    const ContactNetwork net = build_contact_network(s, lo.min_contacts, lo.detector);
    const auto P = network_pressure(net);
    out["p"] = P[0] + P[1] + P[2];
  }
  out["ok"] = bad.empty();
  if (!bad.empty()) out["message"] = bad;
  finite_or_null(out);
  return out;
}

}  // namespace granmix
