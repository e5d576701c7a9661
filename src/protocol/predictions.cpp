// The paper's predictions next to the measurements, for the rows (states) of one run: they
// need quantities across the states of a mixture (nu_c, the D fit, d ln Fv / d ln nu).
#include <cmath>
#include <numbers>

#include "granmix/run.hpp"
#include "granmix/theory.hpp"

using nlohmann::json;

namespace granmix {
namespace {
double num(const json& r, const char* k) {
  auto it = r.find(k);
  return it != r.end() && it->is_number() ? it->get<double>() : NAN;
}
}  // namespace

void add_predictions(std::vector<json>& rows) {
  namespace th = theory;
  if (rows.empty()) return;
  std::vector<double> nu, fv, md, nuc;
  for (const auto& r : rows) {
    nu.push_back(num(r, "nu"));
    fv.push_back(num(r, "Fv"));
    md.push_back(num(r, "mean_Delta"));
    nuc.push_back(num(r, "nu_c"));
  }
  // D of <Delta_c> = D ln(nu/nu_c) over this mixture's states (appendix C)
  double D = NAN;
  try { D = th::fit_D(md, nu, nuc); } catch (const std::exception&) {}
  std::vector<double> dlnfv(rows.size(), NAN);
  if (rows.size() >= 2) {
    try { dlnfv = th::dlnFv_dlnnu(nu, fv); } catch (const std::exception&) {}
  }
  for (std::size_t k = 0; k < rows.size(); ++k) {
    json& r = rows[k];
    const double nu_c = num(r, "nu_c"), v = num(r, "nu"), nu_star = num(r, "nu_star"), cs = num(r, "C_star");
    const double ra = num(r, "r_A"), rb = std::isnan(num(r, "r_B")) ? ra : num(r, "r_B");
    const double n4 = num(r, "N4"), nb = num(r, "N_B");
    const double x = std::log(v / nu_c);  // -eps_v
    r["minus_eps_v"] = x;
    r["D_fit"] = D;
    r["dlnFv_dlnnu"] = dlnfv[k];
    const double fb = n4 > 0 ? nb / n4 : 0.0;
    const th::Bidisperse b{ra, rb, fb};
    const double chi = th::chi_fit(v, nu_c, ra / rb);
    r["chi_fit"] = chi;
    r["g3_chi"] = th::g3(b, chi);
    r["g3_1"] = th::g3(b, 1.0);
    r["Fv_pred_chi"] = th::fv_predict(th::g3(b, chi), nu_star, cs);
    r["Fv_pred_1"] = th::fv_predict(th::g3(b, 1.0), nu_star, cs);
    const double gp = th::g_p(b, chi);
    r["g_p_pred"] = gp;
    const double p0 = th::p0_from(nu_c, num(r, "g_p"), D);
    r["p0_measured"] = p0;
    r["p_pred"] = th::p_predict(p0, nu_star, cs, nu_c, x, 0.0);
    r["p_pred_p0star"] = th::p_predict(th::kP0Star, nu_star, cs, nu_c, x, 0.0);
    const double gs = th::g_s(b, chi);
    r["g_s"] = gs;
    r["g_s_1"] = th::g_s(b, 1.0);
    // Eq. Bpredict as printed carries a factor 2 that belongs to counting each contact once
    // (C* ~ 3): with C* = M4/N4 ~ 6 the derivation K = (r_A/<r>) dp/d(-eps_v)
    // from Eq. pstarmain gives half of it. K_pred is the consistent form, K_pred_literal the
    // formula as printed (docs/validation.md compares both).
    const double kp = th::K_predict(ra, num(r, "mean_r2"), gs, nu_star, cs, nu_c, x, dlnfv[k]);
    r["K_pred"] = 0.5 * kp;
    r["K_pred_literal"] = kp;
  }
}

}  // namespace granmix
