// add_predictions (src/protocol/predictions.cpp): the paper's predictions added to the rows of
// one mixture, checked against the equations written out here by hand (docs/analysis.md):
//   Eq. Bpredict   K = 2 r_A p0* g_s nu* C* / (nu_c sqrt<r^2>) [1 - 2 g x + x (1 - g x) dlnFv/dx],
//                  x = -eps_v = ln(nu/nu_c), p0* = 0.043, g = gamma_p = 0.2;
//   Eq. pstarmain  p = p0 nu* C* / nu_c x (1 - gamma_p x),  p = 2 <r> P / k;
//   Eq. Bmeasure   K = (2 r_A / k) nu dP/dnu = (r_A / <r>) dp/dx   (nu_c fixed: dx = dnu / nu).
// With C* = M4/N4 (each contact counted twice), differentiating Eq. pstarmain as Eq. Bmeasure
// says gives half the printed prefactor of Eq. Bpredict: K_pred must be that derivative and
// K_pred_literal the formula as printed.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "granmix/run.hpp"

using nlohmann::json;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kRA = 1.5e-3;

// ln Fv quadratic in ln nu: d ln Fv / d ln nu = b + 2 c ln nu exactly (the finite differences
// of dlnFv_dlnnu are exact for a quadratic)
constexpr double kA = 0.5, kB = 2.0, kC = 1.5;
double fv_of(double nu) { return std::exp(kA + kB * std::log(nu) + kC * std::log(nu) * std::log(nu)); }
double dlnfv_of(double nu) { return kB + 2 * kC * std::log(nu); }

/// Monodisperse rows: nu* C* = Fv (g_3 = 1), <Delta_c> = D ln(nu/nu_c) exactly.
std::vector<json> mono_rows(double nu_c, double D, const std::vector<double>& nus) {
  std::vector<json> rows;
  for (double nu : nus) {
    const double nu_star = 0.99 * nu, cs = fv_of(nu) / nu_star;
    rows.push_back({{"nu", nu}, {"nu_c", nu_c}, {"Fv", fv_of(nu)}, {"nu_star", nu_star}, {"C_star", cs},
                    {"mean_Delta", D * std::log(nu / nu_c)}, {"r_A", kRA}, {"r_B", nullptr}, {"N4", 1000.0},
                    {"N_B", 0.0}, {"mean_r2", kRA * kRA}, {"g_p", 1.0}});
  }
  return rows;
}

}  // namespace

TEST(Predictions, MonodisperseKIsTheDerivativeOfThePressurePrediction) {
  const double nu_c = 0.646, D = 0.425;
  const std::vector<double> nus{0.69, 0.74, 0.80, 0.82};
  std::vector<json> rows = mono_rows(nu_c, D, nus);
  granmix::add_predictions(rows);
  const double p0 = 0.043, gp = 0.2;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const json& r = rows[k];
    const double nu = nus[k], x = std::log(nu / nu_c);
    ASSERT_TRUE(r.contains("K_pred") && r["K_pred"].is_number()) << r.dump();
    EXPECT_NEAR(r["minus_eps_v"].get<double>(), x, 1e-15);
    EXPECT_NEAR(r["D_fit"].get<double>(), D, 1e-14);
    EXPECT_NEAR(r["dlnFv_dlnnu"].get<double>(), dlnfv_of(nu), 1e-9);
    EXPECT_NEAR(r["g_s"].get<double>(), 1.0, 1e-14);
    // Eq. Bpredict as printed, by hand
    const double fv = fv_of(nu);
    const double literal = 2 * kRA * p0 * 1.0 * fv / (nu_c * kRA) * (1 - 2 * gp * x + x * (1 - gp * x) * dlnfv_of(nu));
    EXPECT_NEAR(r["K_pred_literal"].get<double>(), literal, 1e-12 * literal);
    // (r_A/<r>) dp/dx of Eq. pstarmain (p0*, gamma_p = 0.2) along this family of states, by a
    // central difference in x at fixed nu_c: the consistent K
    auto p_of_x = [&](double xx) {
      const double n = nu_c * std::exp(xx);
      return p0 * fv_of(n) / nu_c * xx * (1 - gp * xx);
    };
    const double h = 1e-5;
    const double dpdx = (p_of_x(x + h) - p_of_x(x - h)) / (2 * h);
    EXPECT_NEAR(r["K_pred"].get<double>(), dpdx, 1e-8 * dpdx) << "nu = " << nu;
    EXPECT_NEAR(r["K_pred"].get<double>(), 0.5 * literal, 1e-12 * literal);
    // Eq. pstarmain without the gamma_p term, with p0* and with the measured p_0 =
    // nu_c g_p D / (2 pi) (appendix C)
    EXPECT_NEAR(r["p_pred_p0star"].get<double>(), p0 * fv / nu_c * x, 1e-12);
    const double p0m = nu_c * 1.0 * D / (2 * kPi);
    EXPECT_NEAR(r["p0_measured"].get<double>(), p0m, 1e-14);
    EXPECT_NEAR(r["p_pred"].get<double>(), p0m * fv / nu_c * x, 1e-12);
    // Eq. isofabriceq1 with g_3 = 1
    EXPECT_NEAR(r["Fv_pred_1"].get<double>(), fv, 1e-12 * fv);
    EXPECT_NEAR(r["Fv_pred_chi"].get<double>(), fv, 1e-12 * fv);
  }
  // one value spelled out: nu = 0.74, x = ln(0.74/0.646) = 0.1358507, Fv = exp(0.5 + 2 ln 0.74
  // + 1.5 ln^2 0.74) = 1.0343635, dlnFv/dx = 2 + 3 ln 0.74 = 1.0966847; bracket = 1 - 0.4 x +
  // x (1 - 0.2 x) 1.0966847 = 1.0905971; K_pred = 0.043 Fv / 0.646 * bracket = 0.0750885
  // (K_pred_literal twice that)
  EXPECT_NEAR(rows[1]["minus_eps_v"].get<double>(), 0.1358507, 1e-7);
  EXPECT_NEAR(rows[1]["Fv"].get<double>(), 1.0343635, 1e-7);
  EXPECT_NEAR(rows[1]["K_pred"].get<double>(), 0.0750885, 1e-7);
  EXPECT_NEAR(rows[1]["K_pred_literal"].get<double>(), 2 * 0.0750885, 2e-7);
}

TEST(Predictions, BidisperseColumnsFollowTheAppendixBFormulas) {
  // One mixture (r_B/r_A = 0.3), two states; every column recomputed from the equations.
  const double ra = kRA, rb = 0.3 * kRA, nu_c = 0.668;
  const std::vector<double> nus{0.72, 0.80};
  const double nA = 900, nB[2] = {300, 2100};  // non-rattlers
  const double Dtrue = 0.4;
  std::vector<json> rows;
  for (int k = 0; k < 2; ++k) {
    const double fb = nB[k] / (nA + nB[k]);
    const double r2 = (1 - fb) * ra * ra + fb * rb * rb;
    rows.push_back({{"nu", nus[k]}, {"nu_c", nu_c}, {"Fv", 2.0 + k}, {"nu_star", 0.95 * nus[k]}, {"C_star", 5.5 + k},
                    {"mean_Delta", Dtrue * std::log(nus[k] / nu_c)}, {"r_A", ra}, {"r_B", rb}, {"N4", nA + nB[k]},
                    {"N_B", nB[k]}, {"mean_r2", r2}, {"g_p", 0.8}});
  }
  granmix::add_predictions(rows);
  const double dlnfv = std::log(3.0 / 2.0) / std::log(0.80 / 0.72);  // two states: one slope
  for (int k = 0; k < 2; ++k) {
    const json& r = rows[k];
    const double nu = nus[k], x = std::log(nu / nu_c);
    const double fb = nB[k] / (nA + nB[k]), fa = 1 - fb;
    const double m1 = fa * ra + fb * rb, m2 = fa * ra * ra + fb * rb * rb, m3 = fa * ra * ra * ra + fb * rb * rb * rb;
    // Eq. omegaapp with the population's <r>
    auto Omega = [&](double rr) { return 2 * kPi * (1 - std::sqrt(1 - std::pow(m1 / (rr + m1), 2))); };
    const double oa = Omega(ra), ob = Omega(rb);
    // Eq. csAcsB1: chi = 1 + (1/Lambda - 1)/2 [1 + erf(a (r_A/r_B - b))], a = (nu/nu_c)^4 / 4,
    // b = 4.5 + a, Lambda = 0.4
    const double a = 0.25 * std::pow(nu / nu_c, 4), b = 4.5 + a;
    const double chi = 1 + 0.5 * (1 / 0.4 - 1) * (1 + std::erf(a * (ra / rb - b)));
    EXPECT_NEAR(r["chi_fit"].get<double>(), chi, 1e-14);
    // Eq. g_3defnbi2 and Eq. g_sdefnbi2
    const double wa = fa / oa, wb = chi * fb / ob;
    const double g3 = (ra * ra * ra * wa + rb * rb * rb * wb) / (m3 * (wa + wb));
    const double gs = m1 / m3 * (ra * ra * wa + rb * rb * wb) / (wa + wb);
    EXPECT_NEAR(r["g3_chi"].get<double>(), g3, 1e-13);
    EXPECT_NEAR(r["g_s"].get<double>(), gs, 1e-13);
    EXPECT_NEAR(r["Fv_pred_chi"].get<double>(), g3 * 0.95 * nu * (5.5 + k), 1e-12);
    EXPECT_NEAR(r["dlnFv_dlnnu"].get<double>(), dlnfv, 1e-12);
    EXPECT_NEAR(r["D_fit"].get<double>(), Dtrue, 1e-14);
    const double literal = 2 * ra * 0.043 * gs * 0.95 * nu * (5.5 + k) / (nu_c * std::sqrt(m2)) *
                           (1 - 0.4 * x + x * (1 - 0.2 * x) * dlnfv);
    EXPECT_NEAR(r["K_pred_literal"].get<double>(), literal, 1e-12 * literal);
    EXPECT_NEAR(r["K_pred"].get<double>(), 0.5 * literal, 1e-12 * literal);
    EXPECT_NEAR(r["p0_measured"].get<double>(), nu_c * 0.8 * Dtrue / (2 * kPi), 1e-14);
  }
}

TEST(Predictions, StatesBelowJammingAndMissingColumnsGiveNoNumbers) {
  // nu <= nu_c: no -eps_v > 0; the D fit skips such states, and a lone state has no slope
  std::vector<json> rows = mono_rows(0.646, 0.425, {0.70});
  granmix::add_predictions(rows);
  EXPECT_TRUE(std::isnan(rows[0]["dlnFv_dlnnu"].get<double>()));
  EXPECT_TRUE(std::isnan(rows[0]["K_pred"].get<double>())) << "one state: no d ln Fv/d ln nu, no K";
  std::vector<json> none;
  granmix::add_predictions(none);
  EXPECT_TRUE(none.empty());
}
