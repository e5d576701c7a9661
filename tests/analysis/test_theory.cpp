// The paper's formulas (granmix/theory.hpp) against hand-computed numbers and their limits.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "granmix/theory.hpp"

using namespace granmix::theory;

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kPhi = 0.05;
}  // namespace

TEST(Theory, MixtureNumbers) {
  EXPECT_DOUBLE_EQ(size_ratio(kPhi, 1000, 50), 1.0);
  EXPECT_NEAR(size_ratio(kPhi, 1000, 22500), 0.1304956, 1e-7);  // paper: 0.1305
  EXPECT_NEAR(beta(1000, 22500), 0.957447, 1e-6);              // paper: 0.957
  EXPECT_NEAR(beta_min(kPhi), 0.047619, 1e-6);                 // Phi/(1+Phi), not 0.5/1.05
  EXPECT_NEAR(size_ratio_from_beta(kPhi, beta_min(kPhi)), 1.0, 1e-14);
  EXPECT_NEAR(n_b_for(kPhi, 1000, 0.079), 101411.856, 1e-3);    // spec: N_B = 1e5, r_B/r_A = 0.079
  for (double nb : {50.0, 400.0, 1500.0, 4000.0, 22500.0}) {
    const double b = beta(1000, nb);
    EXPECT_NEAR(size_ratio_from_beta(kPhi, b), size_ratio(kPhi, 1000, nb), 1e-14);
    EXPECT_NEAR(nb_over_na(b), nb / 1000, 1e-12);
    EXPECT_NEAR(n_b_for(kPhi, 1000, size_ratio(kPhi, 1000, nb)), nb, 1e-8);
  }
}

TEST(Theory, MomentsAndO1O2) {
  // corrected third moment: (1 - beta) r_A^3 + beta r_B^3
  const Moments m = bidisperse_moments(1.0, 0.5, 0.25);
  EXPECT_DOUBLE_EQ(m.r1, 0.875);
  EXPECT_DOUBLE_EQ(m.r2, 0.8125);
  EXPECT_DOUBLE_EQ(m.r3, 0.78125);
  EXPECT_DOUBLE_EQ(O1(m), 0.875 * 0.8125 / 0.78125);
  EXPECT_DOUBLE_EQ(O2(m), std::pow(0.8125, 3) / std::pow(0.78125, 2));
  EXPECT_DOUBLE_EQ(O1T(0.3, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(O2T(0.3, 1.0), 1.0);
  // Eq. o1o2eqnfull1 = Eq. o1o2eqnfull when r_B/r_A follows Eq. radiusratio
  for (double b : {beta_min(kPhi), 0.1, 0.3, 0.5, 0.8, 0.957, 0.999}) {
    const double q = size_ratio_from_beta(kPhi, b);
    EXPECT_NEAR(O1T_phi(b, kPhi), O1T(b, q), 1e-13) << b;
    EXPECT_NEAR(O2T_phi(b, kPhi), O2T(b, q), 1e-13) << b;
    EXPECT_LE(O1T(b, q) * O1T(b, q), O2T(b, q) + 1e-15);  // O_1^2 <= O_2
    EXPECT_LE(O1T(b, q), 1.0 + 1e-15);
  }
  // asymptotes beta -> 1: Phi/(1+Phi) and Phi^2/(1+Phi)^2
  EXPECT_NEAR(O1T_phi(1.0, kPhi), kPhi / (1 + kPhi), 1e-15);
  EXPECT_NEAR(O2T_phi(1.0, kPhi), kPhi * kPhi / ((1 + kPhi) * (1 + kPhi)), 1e-15);
  EXPECT_NEAR(O1T(1 - 1e-12, size_ratio_from_beta(kPhi, 1 - 1e-12)), kPhi / (1 + kPhi), 1e-3);
}

TEST(Theory, JammingFits) {
  const double bmin = beta_min(kPhi);
  EXPECT_DOUBLE_EQ(nu_c_linear(bmin, bmin), 0.646);
  EXPECT_NEAR(nu_c_linear(1.0, bmin), 0.682, 1e-15);
  EXPECT_NEAR(nu_c_linear(0.5, bmin), 0.646 + 0.036 * (0.5 - bmin) / (1 - bmin), 1e-15);
  EXPECT_NEAR(nu_c2(), 0.6783, 1e-12);
  // fit of nu_c1 recovers the line, ignoring beta > 0.8 (saturated) points
  std::vector<double> b{bmin, 0.2, 0.4, 0.6, 0.8, 0.9, 0.957}, nc;
  for (double x : b) nc.push_back(x <= 0.8 ? nu_c_linear(x, bmin, 0.646, 0.690) : 0.6);
  EXPECT_NEAR(fit_nu_c1(b, nc, bmin), 0.690, 1e-12);
  EXPECT_NEAR(minus_eps_v(0.82, 0.646), std::log(0.82 / 0.646), 1e-15);
}

TEST(Theory, SpaceAngleAndCompacity) {
  EXPECT_NEAR(Omega(1.0, 1.0), 2 * kPi * (1 - std::sqrt(3.0) / 2), 1e-15);
  EXPECT_NEAR(Omega(2.5, 2.5), 0.841787214476933, 1e-14);
  EXPECT_NEAR(Omega(1e-12, 1.0), 2 * kPi, 1e-4);  // tiny particle: the neighbour shields a half space
  EXPECT_NEAR(Omega(1.0, 0.75), 0.6062777267246712, 1e-14);
  EXPECT_NEAR(Omega(0.5, 0.75), 0.4 * kPi, 1e-14);  // (0.75/1.25)^2 = 0.36, 1 - 0.8
  // Lambda = Omega(equal) * 6 / (4 pi) = 3 (1 - sqrt3/2) ~ 0.4
  EXPECT_NEAR(linear_compacity(Omega(1, 1), 6), lambda_exact(), 1e-15);
  EXPECT_NEAR(lambda_exact(), 0.40192378864668, 1e-13);
  EXPECT_NEAR(chi_measured(0.5, 6, 1.5, 4), 2.0, 1e-15);
}

TEST(Theory, ChiFit) {
  // small r_B/r_A: chi -> 1/Lambda
  EXPECT_NEAR(chi_fit(0.75, 0.65, 1e3), 1 / kLambdaFit, 1e-12);
  EXPECT_NEAR(chi_fit(0.69, 0.66, 1e3), 2.5, 1e-12);
  // large r_B/r_A (r_A/r_B well below b): chi -> 1; at nu = 2 nu_c, a = 4, b = 8.5
  EXPECT_NEAR(chi_fit(1.3, 0.65, 1.0), 1.0, 1e-12);
  EXPECT_NEAR(chi_fit(0.65, 0.65, -1e3), 1.0, 1e-12);
  // hand values: nu = nu_c, r_A = r_B: a = 0.25, b = 4.75, erf(-0.9375)
  EXPECT_NEAR(chi_fit(0.65, 0.65, 1.0), 1.1386731992242, 1e-12);
  // nu = 0.75, nu_c = 0.65, r_A/r_B = 5
  EXPECT_NEAR(chi_fit(0.75, 0.65, 5.0), 1.7713223710406458, 1e-12);
  // midpoint: r_A/r_B = b gives 1 + (1/Lambda - 1)/2
  const double a = 0.25 * std::pow(0.8 / 0.7, 4);
  EXPECT_NEAR(chi_fit(0.8, 0.7, 4.5 + a), 1.75, 1e-14);
  // increasing in r_A/r_B
  EXPECT_LT(chi_fit(0.75, 0.65, 3.0), chi_fit(0.75, 0.65, 6.0));
}

TEST(Theory, SizeDistributionFactors) {
  // monodisperse (r_B = r_A, any fractions, any chi): g_3 = g_s = g_p = 1
  for (double fb : {0.0, 0.3, 0.9})
    for (double chi : {1.0, 2.0}) {
      const Bidisperse b{1.5, 1.5, fb};
      EXPECT_NEAR(g3(b, chi), 1.0, 1e-14);
      EXPECT_NEAR(g_s(b, chi), 1.0, 1e-14);
      EXPECT_NEAR(g_p(b, chi), 1.0, 1e-14);
    }
  EXPECT_NEAR(g3({1.0, 0.3, 0.0}, 1.7), 1.0, 1e-14);  // no B at all
  // hand values, r_B/r_A = 0.5, f_B = 0.5 (independent computation)
  const Bidisperse b{1.0, 0.5, 0.5};
  EXPECT_NEAR(g3(b, 1.0), 1.2715288113678027, 1e-13);
  EXPECT_NEAR(g_s(b, 1.0), 1.0078875692126352, 1e-13);
  EXPECT_NEAR(g_p(b, 1.0), 0.905591280201448, 1e-13);
  EXPECT_NEAR(g3(b, 1.7), 1.0768372278849565, 1e-13);
  EXPECT_NEAR(g_s(b, 1.7), 0.8827286941165198, 1e-13);
  EXPECT_NEAR(g_p(b, 1.7), 0.79891794092081, 1e-13);
  // units drop out
  EXPECT_NEAR(g3({1.5e-3, 0.75e-3, 0.5}, 1.7), g3(b, 1.7), 1e-13);
  // all particles, chi = 1: g_3^T ~ (1 - beta)^(-2/3), g_s^T ~ (1 - beta)^(-1/3) (section 5/6)
  auto slope = [](auto g) {
    const double e1 = 1e-7, e2 = 1e-9;
    auto at = [&](double e) {
      const double bt = 1 - e;
      return g(Bidisperse{1.0, size_ratio_from_beta(kPhi, bt), bt}, 1.0);
    };
    return std::log(at(e2) / at(e1)) / std::log(e2 / e1);
  };
  EXPECT_NEAR(slope([](const Bidisperse& x, double c) { return g3(x, c); }), -2.0 / 3, 5e-3);
  EXPECT_NEAR(slope([](const Bidisperse& x, double c) { return g_s(x, c); }), -1.0 / 3, 5e-3);
}

TEST(Theory, PressureRelations) {
  // monodisperse: p_0 = nu_c g_p D / (2 pi) = 0.646 * 0.425 / (2 pi) ~ 0.043
  EXPECT_NEAR(p0_from(0.646, 1.0, 0.425), 0.04369, 1e-5);
  EXPECT_NEAR(gamma_p_from(1.2, 1.0, 0.425), 0.255, 1e-12);
  // Eq. pstarmain is Eq. stresseqmodify3 with <Delta_c> = D (-eps_v)
  const double D = 0.425, nuc = 0.66, nu = 0.78, gp = 0.93, bp = 1.15, ns = 0.75, cs = 6.4;
  const double x = minus_eps_v(nu, nuc);
  EXPECT_NEAR(mean_Delta_predict(D, nu, nuc), D * x, 1e-15);
  EXPECT_NEAR(p_predict(p0_from(nuc, gp, D), ns, cs, nuc, x, gamma_p_from(bp, gp, D)),
              p_from_overlaps(ns, cs, D * x, gp, bp), 1e-15);
  EXPECT_NEAR(p_predict(0.043, ns, cs, nuc, x), 0.043 * ns * cs / nuc * x, 1e-15);
  EXPECT_NEAR(p_predict(0.043, ns, cs, nuc, x, 0.2), 0.043 * ns * cs / nuc * x * (1 - 0.2 * x), 1e-15);
  // D fit through the origin, skipping states below jamming
  std::vector<double> nus{0.69, 0.72, 0.75, 0.60}, nucs{0.646, 0.646, 0.66, 0.646}, md;
  for (std::size_t i = 0; i < nus.size(); ++i) md.push_back(i < 3 ? 0.43 * std::log(nus[i] / nucs[i]) : 9.0);
  EXPECT_NEAR(fit_D(md, nus, nucs), 0.43, 1e-14);
  EXPECT_NEAR(fv_predict(1.2, 0.7, 6.0), 5.04, 1e-14);
}

TEST(Theory, BulkModulusPrediction) {
  // Eq. Bpredict by hand
  const double ra = 1.5e-3, r2 = 1.8e-6, gs = 0.9, ns = 0.74, cs = 6.2, nuc = 0.65, nu = 0.78;
  const double x = std::log(nu / nuc), dl = 1.3;
  const double pre = 2 * ra * 0.043 * gs * ns * cs / (nuc * std::sqrt(r2));
  EXPECT_NEAR(K_predict(ra, r2, gs, ns, cs, nuc, x, dl), pre * (1 - 0.4 * x + x * (1 - 0.2 * x) * dl), 1e-14);
  EXPECT_NEAR(K_predict(ra, r2, gs, ns, cs, nuc, x, 0.0, 0.043, 0.0), pre, 1e-14);
  // monodisperse, r_A = sqrt(<r^2>): prefactor 2 p0* nu* C* / nu_c
  EXPECT_NEAR(K_predict(ra, ra * ra, 1.0, ns, cs, nuc, 0.0, 0.0), 2 * 0.043 * ns * cs / nuc, 1e-14);
}

TEST(Theory, LogDerivativeOfFabric) {
  // Fv = c nu^a: d ln Fv / d ln nu = a everywhere, any spacing and order
  std::vector<double> nu{0.82, 0.69, 0.75, 0.72, 0.80, 0.78}, fv;
  for (double v : nu) fv.push_back(3.0 * std::pow(v, 2.5));
  for (double d : dlnFv_dlnnu(nu, fv)) EXPECT_NEAR(d, 2.5, 1e-12);
  // ln Fv quadratic in ln nu: the second-order scheme is exact
  fv.clear();
  for (double v : nu) fv.push_back(std::exp(1.7 * std::log(v) * std::log(v) + 0.3 * std::log(v)));
  const auto d = dlnFv_dlnnu(nu, fv);
  for (std::size_t i = 0; i < nu.size(); ++i) EXPECT_NEAR(d[i], 3.4 * std::log(nu[i]) + 0.3, 1e-10) << nu[i];
  // two points: the secant
  std::vector<double> n2{0.7, 0.8}, f2{2.0, 3.0};
  const auto d2 = dlnFv_dlnnu(n2, f2);
  EXPECT_NEAR(d2[0], std::log(1.5) / std::log(0.8 / 0.7), 1e-14);
  EXPECT_EQ(d2[0], d2[1]);
  std::vector<double> n1{0.7}, f1{2.0};
  EXPECT_TRUE(std::isnan(dlnFv_dlnnu(n1, f1)[0]));
}
