// Statics of the Hertz law through the generic network code: the stiffness matrix with the
// law's tangent (3/2) K delta^{1/2} and the prestress term against finite differences of the
// forces; the KINSOL certificate on a FIRE-relaxed Hertz packing; the linear-response bulk
// modulus against the frozen-contact Newton finite difference (exact) and the paper's
// perturbation (compress, FIRE-relax, dP; contacts may change: approximate).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "eq_helpers.hpp"
#include "granmix/kinsol_certificate.hpp"
#include "granmix/fire.hpp"
#include "granmix/linear_response.hpp"

using namespace granmix;
using namespace granmix::eqtest;

namespace {

Snapshot hertz_overlapping(double nu, std::uint64_t seed) {
  Snapshot s = random_overlapping(100, 100, 0.7, nu, seed);
  s.material.law = "hertz";
  s.material.hertz_restitution = 0.9;
  s.material.hertz_max_overlap = 0.3;  // the random start overlaps a lot; FIRE removes it
  return s;
}

/// FIRE to `tol` from a random overlapping Hertz state.
Snapshot hertz_jammed(double nu, std::uint64_t seed, double tol = 1e-9) {
  System sys(hertz_overlapping(nu, seed));
  FireOptions fo;
  fo.residual_tol = tol;
  const FireResult fr = fire_relax(sys, fo);
  EXPECT_TRUE(fr.converged) << "FIRE: residual " << fr.residual << " after " << fr.steps << " steps";
  EXPECT_FALSE(fr.unjammed);
  return sys.snapshot();
}

const Snapshot& hertz_state() {
  static const Snapshot s = hertz_jammed(0.70, 11);
  return s;
}

}  // namespace

TEST(HertzStatics, StiffnessMatrixMatchesFiniteDifferences) {
  const Snapshot s = hertz_overlapping(0.72, 3);
  const ContactNetwork net = build_contact_network(s);
  ASSERT_GE(net.size(), 40u);
  ASSERT_TRUE(std::holds_alternative<HertzTsuji>(net.law));
  const std::vector<Vec3> u = random_displacements(net, 0.1, 5);
  EXPECT_LT(stiffness_matrix_fd_error(net, u, 1e-5 * net.mean_overlap()), 1e-6);
  const Eigen::MatrixXd H = Eigen::MatrixXd(stiffness_matrix(net, u));
  const double maxH = H.cwiseAbs().maxCoeff();
  EXPECT_LT((H - H.transpose()).cwiseAbs().maxCoeff() / maxH, 1e-14);
}

TEST(HertzStatics, CertificatePassesOnAFireRelaxedPacking) {
  CertificateOptions o;
  const Certificate c = certify_equilibrium(hertz_state(), o);
  EXPECT_TRUE(c.passes) << c.reason;
  EXPECT_TRUE(c.converged);
  EXPECT_LT(c.residual_after, 1e-11);
  EXPECT_GT(c.non_rattlers, 150u);
  std::printf("Hertz FIRE-relaxed N=%zu (%zu non-rattlers, %zu contacts): residual %.2e -> %.2e in %ld iterations\n",
              c.particles, c.non_rattlers, c.contacts, c.residual_before, c.residual_after, c.iterations);
}

TEST(HertzStatics, LinearResponseMatchesFrozenContactNewtonAndThePerturbation) {
  const Snapshot& s = hertz_state();
  const ContactNetwork net = build_contact_network(s);
  const double rA = reference_radius_A(s.radius, s.species);
  const BulkModulus K = linear_bulk_modulus(net, rA);
  ASSERT_TRUE(K.ok) << K.message;
  EXPECT_LT(K.K, 0.9 * K.K_affine);
  EXPECT_NEAR(K.K_energy / K.K - 1, 0, 1e-6);
  // frozen contacts, strained by +-eps and re-balanced by Newton: exact up to O(eps^2)
  const double eps = 1e-7;
  const auto Pf = frozen_strained_pressures(net, eps, 1e-13);
  const double Pp = Pf[0][0] + Pf[0][1] + Pf[0][2], Pm = Pf[1][0] + Pf[1][1] + Pf[1][2];
  const double Kfd = -(Pp - Pm) / (6 * eps) / s.material.hertz_stiffness;  // K' / k_h
  EXPECT_NEAR(K.K / Kfd - 1, 0, 1e-4);
  // the paper's perturbation: d nu = 1.5e-4 each way, FIRE, K = nu dP/dnu / k_h
  const double nu0 = System(s).volume_fraction(), dnu = 1.5e-4;
  const double Kpert = perturbation_nu_dP_dnu(s, nu0, dnu) / s.material.hertz_stiffness;
  std::printf("Hertz nu=%.3f, p = P/k_h = %.3e: K linear response %.6e, frozen Newton %.6e, perturbation %.6e "
              "(rel. %.2e), affine %.6e\n",
              nu0, K.P / s.material.hertz_stiffness, K.K, Kfd, Kpert, Kpert / K.K - 1, K.K_affine);
  EXPECT_NEAR(Kpert / K.K - 1, 0, 0.03);
}
