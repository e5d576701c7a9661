// The bulk modulus K of a relaxed state, by two methods: the paper's perturbation (a
// volumetric step, relaxed again) and the linear response of the static contact network
// (docs/equilibrium.md section 4); which one gives column K, and the fallback between them.
#include "bulk_modulus.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "granmix/linear_response.hpp"
#include "granmix/overlaps.hpp"
#include "granmix/run.hpp"
#include "states_table.hpp"

using nlohmann::json;

namespace granmix {
namespace {

constexpr const char* kTypeName[3] = {"AA", "AB", "BB"};  // contact_type() order

std::size_t count_overlaps(System& sys) {
  std::size_t n = 0;
  for_each_overlap(sys, [&](const Overlap&) { ++n; });
  return n;
}

/// The paper's K: a pure volumetric step nu -> nu (1 + dnu_rel) of the relaxed state, relaxed
/// again; K_t = (2 r_A / k) nu dP_t/dnu from the elastic pressure of each contact type.
json perturbation_modulus(const Stages& st, const Snapshot& relaxed, double dnu_rel, const std::string& tag) {
  const auto t0 = std::chrono::steady_clock::now();
  System sys = st.make_system(relaxed);
  sys.compute_forces();
  const auto p0 = elastic_pressure_by_type(sys);
  const std::size_t c0 = count_overlaps(sys);
  const double nu = sys.volume_fraction();
  const double dnu = dnu_rel * nu;
  const double sc = std::cbrt(nu / (nu + dnu));
  sys.scale_box({sc, sc, sc});
  Driver d = st.make_driver(sys);
  double nr1 = 0;
  const RelaxResult r1 = st.relax(d, "perturb " + tag, nr1);
  const auto p1 = elastic_pressure_by_type(sys);
  const double rA = reference_radius_A(relaxed.radius, relaxed.species);
  const double scale = with_law(sys.contact_law(), [&](const auto& law) { return law.reduced(1.0, rA); }) * nu / dnu;
  json out;
  double sum = 0.0;
  for (int t = 0; t < 3; ++t) {
    const double k = scale * (p1[t] - p0[t]);
    out[std::string("K_perturbation_") + kTypeName[t]] = k;
    sum += k;
  }
  out["K_perturbation"] = sum;
  out["K_contacts_changed"] = double(count_overlaps(sys)) - double(c0);
  out["relax_perturb"] = relax_json(r1, st.tc_aa, nr1);
  out["K_perturbation_ok"] = r1.converged;
  out["K_perturbation_seconds"] = seconds_since(t0);
  return out;
}

/// Linear-response K of the static contact network (docs/equilibrium.md section 4).
json linear_modulus(const Stages& st, const Snapshot& relaxed) {
  const auto t0 = std::chrono::steady_clock::now();
  json out;
  try {
    LinearResponseOptions lo;
    lo.detector = st.cfg.protocol.detector;
    const BulkModulus lk = linear_bulk_modulus(relaxed, lo);
    out["K_linear"] = lk.K;
    for (int t = 0; t < 3; ++t) out[std::string("K_linear_") + kTypeName[t]] = lk.K_part[t];
    out["K_linear_affine"] = lk.K_affine;
    out["K_linear_ok"] = lk.ok;
    if (!lk.ok) out["K_linear_error"] = lk.message;
  } catch (const std::exception& e) {
    out["K_linear_ok"] = false;
    out["K_linear_error"] = e.what();
  }
  out["K_linear_seconds"] = seconds_since(t0);  // network + solve
  return out;
}

}  // namespace

json modulus_columns(const Stages& st, const Snapshot& relaxed, double dnu_rel, const std::string& tag) {
  const auto& P = st.cfg.protocol;
  json out = json::object();
  auto compute = [&](const std::string& m) {
    if (m == "linear" && !out.contains("K_linear_ok")) out.update(linear_modulus(st, relaxed));
    if (m == "perturbation" && !out.contains("K_perturbation_ok"))
      out.update(perturbation_modulus(st, relaxed, dnu_rel, tag));
  };
  auto ok = [&](const std::string& m) { return out.value("K_" + m + "_ok", false); };
  const std::string other = P.bulk_modulus == "linear" ? "perturbation" : "linear";
  compute(P.bulk_modulus);
  // no linear-response cross-check of a frictional packing: it models frictionless contacts
  if (P.bulk_modulus_crosscheck && !relaxed.material.frictional()) compute(other);
  std::string method = P.bulk_modulus;
  if (!ok(method) && !relaxed.material.frictional()) {
    // never a silent failure: K from the other method if that one works, and K_method says so
    compute(other);
    if (ok(other)) {
      std::fprintf(stderr, "granmix: warning: the %s K of %s failed; column K is the %s K\n", method.c_str(),
                   tag.c_str(), other.c_str());
      method = other;
    }
  }
  auto value = [&](const std::string& k) { return out.contains(k) ? out[k] : json(NAN); };
  const std::string src = "K_" + method;
  out["K"] = value(src);
  for (int t = 0; t < 3; ++t) out[std::string("K_") + kTypeName[t]] = value(src + "_" + kTypeName[t]);
  out["K_method"] = method;
  return out;
}

json bulk_modulus_columns(const RunConfig& cfg, const Snapshot& relaxed) {
  const Stages st(cfg);
  System sys = st.make_system(relaxed);
  return flatten(modulus_columns(st, relaxed, cfg.protocol.dnu / sys.volume_fraction(), "snapshot"));
}

}  // namespace granmix
