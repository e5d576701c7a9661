// Static analysis of one packing (include/granmix/analysis.hpp; formulas in docs/analysis.md).
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>
#include <string>

#include "granmix/analysis.hpp"
#include "granmix/rattlers.hpp"
#include "granmix/system.hpp"
#include "granmix/theory.hpp"

namespace granmix {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = std::numbers::pi;

double sphere_volume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }
double ratio_or_nan(double a, double b) { return b != 0 ? a / b : kNaN; }

void add_nn(Tensor3& t, const Vec3& n, double w) {
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) t[a][b] += w * n[a] * n[b];
}
double trace(const Tensor3& t) { return t[0][0] + t[1][1] + t[2][2]; }

// NaN / inf -> JSON null in the object itself (not only when dumped)
nlohmann::json num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }
nlohmann::json num(const Tensor3& t) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& row : t) j.push_back({num(row[0]), num(row[1]), num(row[2])});
  return j;
}
}  // namespace

StaticAnalysis analyze_static(const Snapshot& s, std::span<const Contact> contacts, const AnalysisOptions& opt) {
  const std::size_t n = s.size();
  if (s.radius.size() != n || s.species.size() != n)
    throw std::invalid_argument("analyze_static: position, radius and species differ in length");
  StaticAnalysis a;
  Material mat = s.material;
  if (opt.stiffness > 0) mat.stiffness = opt.stiffness;
  a.stiffness = mat.stiffness;
  a.law = mat.law;
  const ContactLaw law = make_contact_law(mat);
  auto elastic = [&](double delta, double r_eff) {
    return with_law(law, [&](const auto& l) { return l.elastic_force(delta, r_eff); });
  };
  auto reduced = [&](double stress, double r) { return with_law(law, [&](const auto& l) { return l.reduced(stress, r); }); };
  const double V = s.box.volume();
  a.volume = V;
  a.N = n;

  for (const auto& c : contacts) {
    if (c.i >= n || c.j >= n || c.i == c.j)
      throw std::invalid_argument("analyze_static: contact (" + std::to_string(c.i) + ", " + std::to_string(c.j) +
                                  ") does not name two distinct particles of the snapshot");
    if (!(c.overlap > 0) || !std::isfinite(c.overlap))
      throw std::invalid_argument("analyze_static: contact with non-positive or non-finite overlap");
  }

  // ---- contacts per particle, rattlers (non_rattler_mask: iterative removal) ----
  std::vector<std::uint32_t> cp(n, 0), cs(n, 0);
  for (const auto& c : contacts) { ++cp[c.i]; ++cp[c.j]; }
  const std::vector<std::uint8_t> keep = non_rattler_mask(n, contacts, opt.min_contacts);
  for (const auto& c : contacts)
    if (keep[c.i] && keep[c.j]) { ++cs[c.i]; ++cs[c.j]; ++a.contacts4; }
  a.contacts = contacts.size();
  a.M = 2 * a.contacts;
  a.M4 = 2 * a.contacts4;

  // ---- counts, species radii, moments, volume fractions, fabric (particle sums) ----
  double sum_rA = 0, sum_rB = 0;
  double s1 = 0, s2 = 0, s3 = 0, t1 = 0, t2 = 0, t3 = 0;
  double vol_all = 0, vol_nr = 0, fv = 0, fvt = 0;
  double csA = 0, csB = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = s.radius[i], vp = sphere_volume(r);
    const bool is_a = s.species[i] == 0;
    if (is_a) { ++a.N_A_total; sum_rA += r; } else { ++a.N_B_total; sum_rB += r; }
    t1 += r; t2 += r * r; t3 += r * r * r;
    vol_all += vp;
    fvt += vp * cp[i];
    if (keep[i]) {
      if (is_a) { ++a.N_A; csA += cs[i]; } else { ++a.N_B; csB += cs[i]; }
      s1 += r; s2 += r * r; s3 += r * r * r;
      vol_nr += vp;
      fv += vp * cs[i];
    }
  }
  a.N4 = a.N_A + a.N_B;
  a.C = n ? double(a.M) / double(n) : kNaN;
  a.C_star = a.N4 ? double(a.M4) / double(a.N4) : 0.0;  // no network: C* = 0 (documented)
  a.C_star_A = a.N_A ? csA / double(a.N_A) : kNaN;
  a.C_star_B = a.N_B ? csB / double(a.N_B) : kNaN;
  a.beta = n ? double(a.N_B_total) / double(n) : kNaN;
  a.r_A = a.N_A_total ? sum_rA / double(a.N_A_total) : kNaN;
  a.r_B = a.N_B_total ? sum_rB / double(a.N_B_total) : kNaN;
  a.size_ratio = a.r_B / a.r_A;
  const double n4 = double(a.N4);
  a.f_A = a.N4 ? double(a.N_A) / n4 : kNaN;
  a.f_B = a.N4 ? double(a.N_B) / n4 : kNaN;
  a.mean_r = a.N4 ? s1 / n4 : kNaN;
  a.mean_r2 = a.N4 ? s2 / n4 : kNaN;
  a.mean_r3 = a.N4 ? s3 / n4 : kNaN;
  a.mean_r_T = n ? t1 / double(n) : kNaN;
  a.mean_r2_T = n ? t2 / double(n) : kNaN;
  a.mean_r3_T = n ? t3 / double(n) : kNaN;
  a.O1 = theory::O1({a.mean_r, a.mean_r2, a.mean_r3});
  a.O2 = theory::O2({a.mean_r, a.mean_r2, a.mean_r3});
  a.O1T = theory::O1({a.mean_r_T, a.mean_r2_T, a.mean_r3_T});
  a.O2T = theory::O2({a.mean_r_T, a.mean_r2_T, a.mean_r3_T});
  a.nu = vol_all / V;
  a.nu_star = vol_nr / V;  // = N4 (4 pi/3) <r^3> / V
  a.Fv = fv / V;
  a.FvT = fvt / V;
  a.g3 = ratio_or_nan(a.Fv, a.nu_star * a.C_star);

  // ---- appendix B: space angles with <r> over non-rattlers, measured compacity ratio ----
  a.Omega_A = theory::Omega(a.r_A, a.mean_r);
  a.Omega_B = theory::Omega(a.r_B, a.mean_r);
  a.cs_A = theory::linear_compacity(a.Omega_A, a.C_star_A);
  a.cs_B = theory::linear_compacity(a.Omega_B, a.C_star_B);
  a.chi = a.cs_B / a.cs_A;

  // ---- contact sums: fabric tensors, stress, per-type pressure, M4 decomposition ----
  double sl = 0, sd = 0, sd2 = 0, sld = 0;
  std::vector<double> overlap_sum(n, 0.0);  // sum of delta over the stable contacts of p
  for (const auto& c : contacts) {
    const Vec3 d = s.box.minimum_image(s.position[c.j] - s.position[c.i]);
    const double dist = norm(d);
    if (!(dist > 0)) throw std::invalid_argument("analyze_static: two particles at the same position");
    const Vec3 nv = d / dist;
    const double f = elastic(c.overlap, effective_radius(s.radius[c.i], s.radius[c.j]));  // elastic part only
    const double w = dist * f / V;
    add_nn(a.sigma, nv, w);
    const int type = contact_type(s.species[c.i], s.species[c.j]);
    a.P_type[type] += w / 3.0;
    ++a.contacts_type[type];
    add_nn(a.fabric_T, nv, (sphere_volume(s.radius[c.i]) + sphere_volume(s.radius[c.j])) / V);
    if (keep[c.i] && keep[c.j]) {
      add_nn(a.fabric, nv, (sphere_volume(s.radius[c.i]) + sphere_volume(s.radius[c.j])) / V);
      a.P4 += w / 3.0;
      a.P4_type[type] += w / 3.0;
      ++a.contacts4_type[type];
      sl += dist; sd += c.overlap; sd2 += c.overlap * c.overlap; sld += dist * c.overlap;
      overlap_sum[c.i] += c.overlap;
      overlap_sum[c.j] += c.overlap;
    }
  }
  // ---- per contact type: partial coordination with and without rattlers, network fractions ----
  auto per = [](double x, std::size_t count) { return count ? x / double(count) : kNaN; };
  a.C_AA = per(2.0 * double(a.contacts_type[0]), a.N_A_total);
  a.C_AB = per(double(a.contacts_type[1]), a.N_A_total);
  a.C_BA = per(double(a.contacts_type[1]), a.N_B_total);
  a.C_BB = per(2.0 * double(a.contacts_type[2]), a.N_B_total);
  a.C_star_AA = per(2.0 * double(a.contacts4_type[0]), a.N_A);
  a.C_star_AB = per(double(a.contacts4_type[1]), a.N_A);
  a.C_star_BA = per(double(a.contacts4_type[1]), a.N_B);
  a.C_star_BB = per(2.0 * double(a.contacts4_type[2]), a.N_B);
  a.network_fraction_A = per(double(a.N_A), a.N_A_total);
  a.network_fraction_B = per(double(a.N_B), a.N_B_total);
  a.P = trace(a.sigma) / 3.0;
  a.p_n = reduced(a.P, a.r_A);
  a.p = reduced(a.P, a.mean_r);
  a.p4 = reduced(a.P4, a.mean_r);

  const double m4 = double(a.contacts4);
  if (a.contacts4) {
    a.mean_l = sl / m4;
    a.mean_delta = sd / m4;
    a.mean_delta2 = sd2 / m4;
    a.cov_l_delta = sld / m4 - a.mean_l * a.mean_delta;
  } else {
    a.mean_l = a.mean_delta = a.mean_delta2 = a.cov_l_delta = kNaN;
  }
  a.term_mean = a.mean_r * a.mean_l * a.mean_delta / a.mean_r3;
  a.term_fluct = a.mean_r * a.cov_l_delta / a.mean_r3;
  a.mean_Delta = a.mean_delta / a.mean_r;

  // ---- appendix C: g_p, b_p (Eq. pfinaleqn1) and g_p under delta_p ~ C_p^2 (Eq. g_pdefnbi21) ----
  if (a.N4 && a.contacts4) {
    double sxphi = 0, sx3 = 0, src2 = 0, sc2 = 0;
    const double norm_phi = a.C_star * a.mean_delta;
    for (std::size_t i = 0; i < n; ++i) {
      if (!keep[i]) continue;
      const double xi = s.radius[i] / a.mean_r;
      sxphi += xi * overlap_sum[i] / norm_phi;
      sx3 += xi * xi * xi;
      const double c2 = double(cs[i]) * double(cs[i]);
      src2 += s.radius[i] * c2;
      sc2 += c2;
    }
    const double mean_xi3 = sx3 / n4;
    a.g_p = (sxphi / n4) / mean_xi3;
    const double mD2 = a.mean_delta2 / (a.mean_r * a.mean_r);
    a.b_p = mD2 / (mean_xi3 * a.mean_Delta * a.mean_Delta);
    a.g_p_contacts = a.mean_r * a.mean_r / a.mean_r3 * (src2 / sc2);
  } else {
    a.g_p = a.b_p = a.g_p_contacts = kNaN;
  }

  if (opt.per_particle) {
    a.contacts_per_particle = std::move(cp);
    a.stable_contacts = std::move(cs);
    a.non_rattler = keep;
  }
  return a;
}

StaticAnalysis analyze_static(const Snapshot& s, const std::string& detector, const AnalysisOptions& opt) {
  auto det = make_detector(detector);
  const auto c = find_contacts(*det, s.box, s.position, s.radius);
  return analyze_static(s, c, opt);
}

nlohmann::json to_json_object(const StaticAnalysis& a, bool per_particle) {
  nlohmann::json j;
  // counts
  j["N"] = a.N;
  j["N_A_total"] = a.N_A_total;
  j["N_B_total"] = a.N_B_total;
  j["N_A"] = a.N_A;
  j["N_B"] = a.N_B;
  j["N4"] = a.N4;
  j["contacts"] = a.contacts;
  j["contacts4"] = a.contacts4;
  j["M"] = a.M;
  j["M4"] = a.M4;
  j["C"] = num(a.C);
  j["C_star"] = num(a.C_star);
  j["C_star_A"] = num(a.C_star_A);
  j["C_star_B"] = num(a.C_star_B);
  j["beta"] = num(a.beta);
  // radii and moments
  j["r_A"] = num(a.r_A);
  j["r_B"] = num(a.r_B);
  j["size_ratio"] = num(a.size_ratio);
  j["f_A"] = num(a.f_A);
  j["f_B"] = num(a.f_B);
  j["mean_r"] = num(a.mean_r);
  j["mean_r2"] = num(a.mean_r2);
  j["mean_r3"] = num(a.mean_r3);
  j["mean_r_T"] = num(a.mean_r_T);
  j["mean_r2_T"] = num(a.mean_r2_T);
  j["mean_r3_T"] = num(a.mean_r3_T);
  j["O1"] = num(a.O1);
  j["O2"] = num(a.O2);
  j["O1T"] = num(a.O1T);
  j["O2T"] = num(a.O2T);
  // volume fractions and fabric
  j["volume"] = num(a.volume);
  j["nu"] = num(a.nu);
  j["nu_star"] = num(a.nu_star);
  j["Fv"] = num(a.Fv);
  j["FvT"] = num(a.FvT);
  j["fabric"] = num(a.fabric);
  j["fabric_T"] = num(a.fabric_T);
  j["g3"] = num(a.g3);
  j["Omega_A"] = num(a.Omega_A);
  j["Omega_B"] = num(a.Omega_B);
  j["cs_A"] = num(a.cs_A);
  j["cs_B"] = num(a.cs_B);
  j["chi"] = num(a.chi);
  // stress
  j["stiffness"] = num(a.stiffness);
  j["law"] = a.law;
  j["sigma"] = num(a.sigma);
  j["P"] = num(a.P);
  j["P_AA"] = num(a.P_type[0]);
  j["P_AB"] = num(a.P_type[1]);
  j["P_BB"] = num(a.P_type[2]);
  j["P4"] = num(a.P4);
  // per contact type
  const char* types[3] = {"AA", "AB", "BB"};
  for (int t = 0; t < 3; ++t) {
    j[std::string("contacts_") + types[t]] = a.contacts_type[t];
    j[std::string("contacts4_") + types[t]] = a.contacts4_type[t];
    j[std::string("P4_") + types[t]] = num(a.P4_type[t]);
  }
  j["C_AA"] = num(a.C_AA);
  j["C_AB"] = num(a.C_AB);
  j["C_BA"] = num(a.C_BA);
  j["C_BB"] = num(a.C_BB);
  j["C_star_AA"] = num(a.C_star_AA);
  j["C_star_AB"] = num(a.C_star_AB);
  j["C_star_BA"] = num(a.C_star_BA);
  j["C_star_BB"] = num(a.C_star_BB);
  j["network_fraction_A"] = num(a.network_fraction_A);
  j["network_fraction_B"] = num(a.network_fraction_B);
  j["p_n"] = num(a.p_n);
  j["p"] = num(a.p);
  j["p4"] = num(a.p4);
  j["mean_l"] = num(a.mean_l);
  j["mean_delta"] = num(a.mean_delta);
  j["mean_delta2"] = num(a.mean_delta2);
  j["cov_l_delta"] = num(a.cov_l_delta);
  j["term_mean"] = num(a.term_mean);
  j["term_fluct"] = num(a.term_fluct);
  j["mean_Delta"] = num(a.mean_Delta);
  j["g_p"] = num(a.g_p);
  j["b_p"] = num(a.b_p);
  j["g_p_contacts"] = num(a.g_p_contacts);
  if (per_particle) {
    j["contacts_per_particle"] = a.contacts_per_particle;
    j["stable_contacts"] = a.stable_contacts;
    j["non_rattler"] = a.non_rattler;
  }
  return j;
}

void to_json(nlohmann::json& j, const StaticAnalysis& a) { j = to_json_object(a, false); }

}  // namespace granmix
