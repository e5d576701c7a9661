// Stiffness matrix against finite differences; linear-response bulk modulus against lattices
// with analytic K, against a frozen-contact Newton finite difference, and against the paper's
// perturbation measurement (compress, FIRE-relax, measure dP).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "eq_helpers.hpp"
#include "granmix/kinsol_certificate.hpp"
#include "granmix/fire.hpp"
#include "granmix/linear_response.hpp"

using namespace granmix;
using namespace granmix::eqtest;

namespace {

/// Analytic K of a Bravais lattice with z contacts per particle, volume per particle v,
/// contact length a and overlap delta (no non-affine relaxation, see docs/equilibrium.md):
/// K' = (z/2) (k a^2 + 2 k delta a) / (9 v), K = (2 r / k) K'.
double lattice_K(double z, double v, double a, double delta, double r) {
  return 2 * r * (z / 2) * (a * a + 2 * delta * a) / (9 * v);
}

}  // namespace

TEST(ContactNetwork, StiffnessMatrixMatchesFiniteDifferences) {
  // an unrelaxed random bidisperse state (large overlaps, no equilibrium needed) with a random
  // displacement, so that every term of the Jacobian, including the geometric one, is exercised
  const Snapshot s = random_overlapping(60, 60, 0.6, 0.72, 3);
  const ContactNetwork net = build_contact_network(s);
  ASSERT_GE(net.size(), 40u);
  const std::vector<Vec3> u = random_displacements(net, 0.3, 5);
  EXPECT_LT(stiffness_matrix_fd_error(net, u, 1e-4 * net.mean_overlap()), 1e-6) << "max |H_fd - H| / max |H|";
  const Eigen::MatrixXd Hd = Eigen::MatrixXd(stiffness_matrix(net, u));
  const std::size_t n = net.size();
  const double maxH = Hd.cwiseAbs().maxCoeff();
  // symmetric, and every row sums to zero (rigid translation)
  EXPECT_LT((Hd - Hd.transpose()).cwiseAbs().maxCoeff() / maxH, 1e-14);
  Eigen::VectorXd tx = Eigen::VectorXd::Zero(3 * n);
  for (std::size_t p = 0; p < n; ++p) tx[3 * p] = 1.0;
  EXPECT_LT((Hd * tx).cwiseAbs().maxCoeff() / maxH, 1e-12);
  // the pinned matrix is the full one without particle 0's rows and columns
  const Eigen::MatrixXd Hr = Eigen::MatrixXd(stiffness_matrix(net, u, 0));
  EXPECT_EQ(Hr.rows(), Eigen::Index(3 * (n - 1)));
  EXPECT_DOUBLE_EQ(Hr(0, 0), Hd(3, 3));
  EXPECT_DOUBLE_EQ(Hr(4, 7), Hd(7, 10));
}

TEST(ContactNetwork, GeometricTermHasTheRightSign) {
  // two particles along x, overlap delta: transverse stiffness -f/l, longitudinal k
  Snapshot s;
  const double d = 0.02 * kR, l = 2 * kR - d;
  s.box = Box({20 * kR, 20 * kR, 20 * kR});
  s.position = {{5 * kR + l, 5 * kR, 5 * kR}, {5 * kR, 5 * kR, 5 * kR}};
  s.radius = {kR, kR};
  s.species = {0, 0};
  const ContactNetwork net = build_contact_network(s, 1);
  ASSERT_EQ(net.bonds.size(), 1u);
  const Eigen::MatrixXd H = Eigen::MatrixXd(stiffness_matrix(net));
  const double k = s.material.stiffness, f = k * d;
  EXPECT_NEAR(H(0, 0), k, 1e-9 * k);
  EXPECT_NEAR(H(1, 1), -f / l, 1e-9 * k);
  EXPECT_NEAR(H(2, 2), -f / l, 1e-9 * k);
  EXPECT_NEAR(H(0, 3), -k, 1e-9 * k);
}

TEST(LinearResponse, SimpleCubicAnalytic) {
  const double delta = 0.01 * kR;
  const Snapshot s = sc_lattice(4, kR, delta);
  const BulkModulus K = linear_bulk_modulus(s);
  ASSERT_TRUE(K.ok) << K.message;
  const double a = 2 * kR - delta;
  const double expect = lattice_K(6, a * a * a, a, delta, kR);  // = 2r (a + 2 delta) / (3 a^2)
  EXPECT_NEAR(expect, 2 * kR * (a + 2 * delta) / (3 * a * a), 1e-15);
  EXPECT_NEAR(K.K / expect - 1, 0, 1e-12);
  EXPECT_NEAR(K.K_affine / expect - 1, 0, 1e-12);
  EXPECT_LT(K.xi_norm, 1e-12);
  EXPECT_EQ(K.contacts, 3u * 64u);
  EXPECT_NEAR(K.P / (s.material.stiffness * delta / (a * a)) - 1, 0, 1e-12);  // P = k delta / a^2
  EXPECT_NEAR(K.K_part[0], K.K, 1e-15);
  EXPECT_EQ(K.K_part[1], 0.0);
  std::printf("sc lattice: K = %.12f (analytic %.12f), K(delta->0) = 1/3\n", K.K, expect);
}

TEST(LinearResponse, FccAnalyticAndSplit) {
  const double delta = 0.02 * kR;
  // corner sublattice labelled B: half of the contacts are AB, half AA, none BB
  const Snapshot s = fcc_lattice(3, kR, delta, 1);
  const BulkModulus K = linear_bulk_modulus(s);
  ASSERT_TRUE(K.ok) << K.message;
  const double a = 2 * kR - delta;
  const double expect = lattice_K(12, a * a * a / std::numbers::sqrt2, a, delta, kR);
  EXPECT_NEAR(K.K / expect - 1, 0, 1e-12);
  EXPECT_NEAR(K.K_part[0] / (0.5 * expect) - 1, 0, 1e-12);
  EXPECT_NEAR(K.K_part[1] / (0.5 * expect) - 1, 0, 1e-12);
  EXPECT_EQ(K.K_part[2], 0.0);
  // same with the iterative solver
  LinearResponseOptions o;
  o.solver = "cg";
  const BulkModulus Kc = linear_bulk_modulus(s, o);
  EXPECT_NEAR(Kc.K / expect - 1, 0, 1e-12);
  std::printf("fcc lattice: K = %.12f (analytic %.12f; 2 sqrt2/3 = %.6f at delta -> 0)\n", K.K, expect,
              2 * std::numbers::sqrt2 / 3);
}

TEST(LinearResponse, JammedPackingMatchesFrozenContactNewton) {
  // Exact check of the non-affine part: strain the frozen network by +-eps and re-solve the
  // force balance with KINSOL; the central difference of the partial pressures is K.
  const Snapshot s = jammed_packing(100, 100, 0.7, 0.70, 11);
  const ContactNetwork net = build_contact_network(s);
  const double rA = reference_radius_A(s.radius, s.species);
  const BulkModulus K = linear_bulk_modulus(net, rA);
  ASSERT_TRUE(K.ok) << K.message;
  EXPECT_GT(K.xi_norm, 1e-4);                  // disordered: real non-affine relaxation
  EXPECT_LT(K.K, 0.9 * K.K_affine);            // ... which softens the packing
  EXPECT_NEAR(K.K_energy / K.K - 1, 0, 1e-8);  // energy and pressure routes agree at equilibrium
  const double eps = 1e-6;  // linear strain; eps_v = 3 eps
  const auto P = frozen_strained_pressures(net, eps, 1e-12);
  const std::array<double, 3>& Pp = P[0];
  const std::array<double, 3>& Pm = P[1];
  const double scale = 2 * rA / s.material.stiffness;
  double Kfd = 0.0;
  for (int t = 0; t < 3; ++t) {
    const double Kt = -scale * (Pp[t] - Pm[t]) / (6 * eps);  // -dP/d eps_v
    Kfd += Kt;
    EXPECT_NEAR(K.K_part[t], Kt, 1e-6 * K.K) << "type " << t;
  }
  EXPECT_NEAR(K.K / Kfd - 1, 0, 1e-6);
  std::printf("jammed N=%zu (non-rattlers), nu=0.70: K = %.8f (AA %.6f AB %.6f BB %.6f), frozen-contact FD %.8f, "
              "affine %.6f, solve %.2e s\n",
              K.particles, K.K, K.K_part[0], K.K_part[1], K.K_part[2], Kfd, K.K_affine, K.seconds);
}

TEST(LinearResponse, JammedPackingMatchesPaperPerturbation) {
  // The paper's measurement: compress by d nu ~ 1.5e-4, FIRE-relax, K = (2 r_A/k) nu dP/dnu
  // (here as a central difference, +- d nu). Contacts may change, so agreement is approximate.
  const Snapshot s = jammed_packing(100, 100, 0.7, 0.70, 11);
  const double rA = reference_radius_A(s.radius, s.species);
  const BulkModulus K = linear_bulk_modulus(s);
  ASSERT_TRUE(K.ok);
  const double nu0 = 0.70, dnu = 1.5e-4;
  const double Kfd = (2 * rA / s.material.stiffness) * perturbation_nu_dP_dnu(s, nu0, dnu);
  std::printf("paper perturbation (d nu = %.1e, FIRE 1e-10): K = %.6f, linear response %.6f (rel. diff %.2e)\n", dnu,
              Kfd, K.K, Kfd / K.K - 1);
  EXPECT_NEAR(Kfd / K.K - 1, 0, 0.02);
}

// Linear response against the paper's perturbation across nu, for the monodisperse reference
// (N_B = 50, r_B = r_A) and a mixture (N_B = 1500, r_B/r_A = 0.32); run with
// --gtest_also_run_disabled_tests. States: random positions at nu, FIRE to 1e-8, Newton polish
// (FIRE cannot go much below 1e-9 near jamming: FireResult::precision_floor). Perturbation:
// +-d nu = 1.5e-4, FIRE to 1e-9 (conv = both relaxations converged).
TEST(LinearResponse, DISABLED_AgainstPerturbationAcrossNu) {
  using clock = std::chrono::steady_clock;
  auto secs = [](clock::time_point a) { return std::chrono::duration<double>(clock::now() - a).count(); };
  std::printf("N_B  r_B/r_A  nu    p_n      K_linear  K_pert(+-)  K_pert(+)  rel(+-)   rel(+)  conv t_lin[s] t_pert[s] N4\n");
  for (int n_b : {50, 1500}) {
    const double ratio = std::cbrt(0.05 * 1000.0 / n_b);
    for (double nu : {0.66, 0.69, 0.72, 0.75, 0.78, 0.82}) {
      std::fflush(stdout);
      Snapshot s;
      try {
        s = jammed_packing(1000, n_b, ratio, nu, 31, 1e-8);
      } catch (const std::exception& e) {
        std::printf("%5d %6.3f %5.2f  -- %s\n", n_b, ratio, nu, e.what());
        continue;
      }
      const double rA = reference_radius_A(s.radius, s.species);
      auto t0 = clock::now();
      const BulkModulus K = linear_bulk_modulus(s);
      const double tl = secs(t0);
      t0 = clock::now();
      const double dnu = 1.5e-4;
      double P[3];
      int k = 0;
      bool conv = true;
      for (double d : {dnu, -dnu, 0.0}) {
        System sys(s);
        if (d != 0.0) {
          const double f = std::cbrt(nu / (nu + d));
          sys.scale_box({f, f, f});
          FireOptions fo;
          fo.residual_tol = 1e-9;
          fo.max_steps = 300000;
          conv = fire_relax(sys, fo).converged && conv;
        }
        sys.compute_forces();
        P[k++] = sys.pressure();
      }
      const double tp = secs(t0);  // both relaxed perturbations (the one-sided K needs one)
      const double sc = 2 * rA / s.material.stiffness * nu;
      const double Kc = sc * (P[0] - P[1]) / (2 * dnu), K1 = sc * (P[0] - P[2]) / dnu;
      std::printf("%5d %6.3f %5.2f %8.2e %9.5f %10.5f %10.5f %9.1e %9.1e %3d %8.3f %8.3f %6zu\n", n_b, ratio, nu,
                  2 * rA * K.P / s.material.stiffness, K.K, Kc, K1, Kc / K.K - 1, K1 / K.K - 1, int(conv), tl, tp,
                  K.particles);
    }
  }
}

TEST(LinearResponse, AFrictionalPackingIsRefusedByName) {
  // the network keeps normal springs only: a frictional packing's tangential springs would be
  // missing from K, the tensor and the certificate, so each refuses it instead of answering
  Snapshot s = eqtest::sc_lattice(3, eqtest::kR, 1e-5);
  s.material = eqtest::elastic_material();
  EXPECT_NO_THROW(build_contact_network(s));
  s.material.friction = 0.1;
  try {
    build_contact_network(s);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("material.friction = 0.1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(linear_bulk_modulus(s), std::invalid_argument);
  EXPECT_THROW(linear_elastic_tensor(s), std::invalid_argument);
}
