// The 6x6 elastic tensor by linear response (linear_elastic_tensor): lattices with closed-form
// central-force constants, the prestress term's asymmetry, K against linear_bulk_modulus, every
// column against a frozen-contact Newton finite difference (KINSOL; linear and Hertz laws),
// against the strain perturbations of the box relaxed again (elastic_perturbation), the
// isotropy of a random packing and G/K falling towards jamming.
#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <variant>

#include "eq_helpers.hpp"
#include "granmix/config.hpp"
#include "granmix/kinsol_certificate.hpp"
#include "granmix/linear_response.hpp"
#include "granmix/run.hpp"

using namespace granmix;
using namespace granmix::eqtest;
using Mat6 = Eigen::Matrix<double, 6, 6>;

namespace {

/// The Voigt strain b as a symmetric 3x3 matrix of amplitude h (engineering shear).
Eigen::Matrix3d voigt_strain(int b, double h) {
  Eigen::Matrix3d e = Eigen::Matrix3d::Zero();
  const int i = kVoigtPair[b][0], j = kVoigtPair[b][1];
  if (i == j) e(i, i) = h;
  else e(i, j) = e(j, i) = h / 2;
  return e;
}

/// Stress (1/V) sum f l n n (compressive positive, Voigt order) of `net` at displacements u,
/// with V the given volume.
std::array<double, 6> network_stress(const ContactNetwork& net, const std::vector<Vec3>& u, double V) {
  std::array<double, 6> s{};
  for (const auto& b : net.bonds) {
    const Vec3 d = b.d0 + u[b.a] - u[b.b];
    const double l = norm(d);
    const double g = net.force(b, b.rest - l) / l;
    for (int a = 0; a < 6; ++a) s[a] += g * d[kVoigtPair[a][0]] * d[kVoigtPair[a][1]];
  }
  for (auto& x : s) x /= V;
  return s;
}

/// The network deformed affinely by x -> (I + eps) x (positions and branch vectors).
ContactNetwork deformed(const ContactNetwork& net, const Eigen::Matrix3d& eps) {
  ContactNetwork out = net;
  const Eigen::Matrix3d F = Eigen::Matrix3d::Identity() + eps;
  auto map = [&](const Vec3& v) {
    const Eigen::Vector3d w = F * Eigen::Vector3d(v[0], v[1], v[2]);
    return Vec3{w[0], w[1], w[2]};
  };
  for (auto& x : out.x0) x = map(x);
  for (auto& b : out.bonds) b.d0 = map(b.d0);
  return out;
}

double max_abs(const Mat6& M) { return M.cwiseAbs().maxCoeff(); }

/// The tensor of `net` column by column from the frozen network strained by +-h along each
/// Voigt strain (shear included, which the box cannot do) and re-balanced by KINSOL:
/// C(:, b) = -d sigma / d e_b.
Mat6 frozen_contact_tensor(const ContactNetwork& net, double h) {
  const double V = net.box.volume();
  Mat6 Cfd;
  for (int b = 0; b < 6; ++b) {
    std::array<double, 6> sp{}, sm{};
    for (int side = 0; side < 2; ++side) {
      const Eigen::Matrix3d e = voigt_strain(b, side == 0 ? h : -h);
      const ContactNetwork dn = deformed(net, e);
      NewtonOptions no;
      no.ftol = 1e-12;
      const NewtonResult nr = solve_force_balance(dn, no);
      if (!nr.converged) throw std::runtime_error("frozen_contact_tensor: " + nr.flag_name + " " + nr.message);
      (side == 0 ? sp : sm) = network_stress(dn, nr.u, V * (Eigen::Matrix3d::Identity() + e).determinant());
    }
    for (int a = 0; a < 6; ++a) Cfd(a, b) = -(sp[a] - sm[a]) / (2 * h);
  }
  return Cfd;
}


}  // namespace

TEST(ElasticTensor, FccClosedFormWithPrestress) {
  // nearest-neighbour springs k, contact length l = 2r - delta, cubic cell c = l sqrt 2,
  // f = k delta, P = 8 f l / c^3 (4 particles x 6 bonds per cell):
  //   C11 = 4 (k l^2 + f l) / c^3 - P,  C12 = 2 (k l^2 + f l) / c^3 + P,  C44 = 2 (k l^2 + f l) / c^3 - P
  // (Born term plus prestress term; no non-affine relaxation in a Bravais lattice); at delta -> 0:
  // C11 = 2k/c, C12 = C44 = k/c.
  for (double rel : {0.02, 1e-7}) {
    const double delta = rel * kR;
    const Snapshot s = fcc_lattice(3, kR, delta);
    const ElasticTensor E = linear_elastic_tensor(s);
    ASSERT_TRUE(E.ok) << E.message;
    const double k = s.material.stiffness, l = 2 * kR - delta, c = l * std::numbers::sqrt2, f = k * delta;
    const double b = (k * l * l + f * l) / (c * c * c), P = 8 * f * l / (c * c * c);
    // the overlap 2r - l rounds to ulp(2r) / delta: 3e-9 of it at delta = 1e-7 r
    EXPECT_NEAR(E.P / P - 1, 0, rel < 1e-6 ? 1e-7 : 1e-12);
    const double C11 = 4 * b - P, C12 = 2 * b + P, C44 = 2 * b - P;
    Mat6 expect = Mat6::Zero();
    for (int a = 0; a < 3; ++a) {
      for (int q = 0; q < 3; ++q) expect(a, q) = a == q ? C11 : C12;
      expect(a + 3, a + 3) = C44;
    }
    EXPECT_LT(max_abs(E.C - expect) / C11, 1e-12) << "delta/r = " << rel << "\n" << E.C;
    EXPECT_EQ(E.solver, "");  // Xi = 0: no solve
    if (rel < 1e-6) {
      EXPECT_NEAR(E.C(0, 0) / (2 * k / c) - 1, 0, 1e-6);
      EXPECT_NEAR(E.C(0, 1) / (k / c) - 1, 0, 1e-6);
      EXPECT_NEAR(E.C(3, 3) / (k / c) - 1, 0, 1e-6);
    }
    // cubic: isotropic averages and Zener's ratio 2 C44 / (C11 - C12)
    EXPECT_NEAR(E.zener, 2 * C44 / (C11 - C12), 1e-12);
    EXPECT_NEAR(E.G, (3 * (C11 - C12) + 3 * 3 * C44) / 15, 1e-9 * C11);
    EXPECT_GT(E.anisotropy, 0.1);  // fcc is not isotropic (zener ~ 2)
    std::printf("fcc delta/r=%.0e: C11 %.6e C12 %.6e C44 %.6e (2k/c %.6e, k/c %.6e), zener %.4f\n", rel, E.C(0, 0),
                E.C(0, 1), E.C(3, 3), 2 * k / c, k / c, E.zener);
  }
}

TEST(ElasticTensor, SimpleCubicClosedForm) {
  // springs along the axes, length a: C11 = k/a exactly (the prestress cancels the f l part of
  // the Born term), C12 = P, C44 = -P (P = f/a^2: the prestressed cubic lattice is unstable
  // in shear), and K = (C11 + 2 C12)/3 = today's linear K'.
  const double delta = 0.01 * kR;
  const Snapshot s = sc_lattice(4, kR, delta);
  const ElasticTensor E = linear_elastic_tensor(s);
  ASSERT_TRUE(E.ok) << E.message;
  const double k = s.material.stiffness, a = 2 * kR - delta, P = k * delta / (a * a);
  EXPECT_NEAR(E.C(0, 0) / (k / a) - 1, 0, 1e-12);
  EXPECT_NEAR(E.C(1, 2) / P - 1, 0, 1e-12);
  EXPECT_NEAR(E.C(4, 4) / -P - 1, 0, 1e-12);
  EXPECT_NEAR(E.C(3, 0), 0.0, 1e-12 * k / a);
  const BulkModulus K = linear_bulk_modulus(s);
  EXPECT_NEAR(E.K / K.K_prime - 1, 0, 1e-12);
}

TEST(ElasticTensor, JammedPackingAgainstFrozenContactNewton) {
  // Every column exactly, against the frozen network strained and re-balanced by KINSOL.
  const Snapshot s = jammed_packing(100, 100, 0.7, 0.70, 11);
  const ContactNetwork net = build_contact_network(s);
  const ElasticTensor E = linear_elastic_tensor(net);
  ASSERT_TRUE(E.ok) << E.message;
  EXPECT_LT(E.solve_residual, 1e-8);
  const Mat6 Cfd = frozen_contact_tensor(net, 1e-6);
  const double scale = max_abs(E.C);
  EXPECT_LT(max_abs(E.C - Cfd) / scale, 1e-5) << "linear response\n" << E.C << "\nfrozen-contact FD\n" << Cfd;
  // the non-affine relaxation softens every diagonal entry
  for (int a = 0; a < 6; ++a) EXPECT_LT(E.C(a, a), E.C_affine(a, a)) << a;
  // prestress asymmetry: C_ab - C_ba = sigma_a [b <= 3] - sigma_b [a <= 3], nothing else
  Mat6 asym;
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b) asym(a, b) = (b < 3 ? E.stress[a] : 0.0) - (a < 3 ? E.stress[b] : 0.0);
  EXPECT_LT(max_abs(E.C - E.C.transpose() - asym) / scale, 1e-8);
  EXPECT_GT(max_abs(asym), 0.0);
  // energy route = stress route at force balance
  EXPECT_LT(max_abs(E.C - E.C_energy) / scale, 1e-7);
  // K from the tensor is today's linear K
  const BulkModulus K = linear_bulk_modulus(net, reference_radius_A(s.radius, s.species));
  EXPECT_NEAR(E.K / K.K_prime - 1, 0, 1e-10);
  EXPECT_NEAR(E.P / K.P - 1, 0, 1e-12);
  std::printf("jammed N=%zu: K %.6e G %.6e Pa (G/K %.4f), max |C - C_fd| / max |C| = %.2e, anisotropy %.3f\n",
              E.particles, E.K, E.G, E.G / E.K, max_abs(E.C - Cfd) / scale, E.anisotropy);
}

TEST(ElasticTensor, HertzPackingAgainstFrozenContactNewton) {
  // The law's tangent k_c = (3/2) K delta^(1/2) and force in every term: a Hertz packing, FIRE
  // and the Newton polish, against the frozen-contact tensor; K against linear_bulk_modulus.
  Snapshot s = random_overlapping(100, 100, 0.7, 0.70, 11);
  s.material.law = "hertz";
  s.material.hertz_restitution = 0.9;
  s.material.hertz_max_overlap = 0.3;
  System sys(s);
  FireOptions fo;
  fo.residual_tol = 1e-9;
  ASSERT_TRUE(fire_relax(sys, fo).converged);
  Snapshot h = sys.snapshot();
  CertificateOptions co;
  co.keep_positions = true;
  co.residual_tol = 1.0;
  const Certificate c = certify_equilibrium(h, co);
  ASSERT_TRUE(c.converged) << c.reason;
  h.position = c.positions;
  const ContactNetwork net = build_contact_network(h);
  ASSERT_FALSE(std::holds_alternative<LinearSpringDashpot>(net.law));
  const ElasticTensor E = linear_elastic_tensor(net);
  ASSERT_TRUE(E.ok) << E.message;
  const Mat6 Cfd = frozen_contact_tensor(net, 1e-6);
  EXPECT_LT(max_abs(E.C - Cfd) / max_abs(E.C), 1e-5) << "linear response\n" << E.C << "\nfrozen-contact FD\n" << Cfd;
  const BulkModulus K = linear_bulk_modulus(net, reference_radius_A(h.radius, h.species));
  EXPECT_NEAR(E.K / K.K_prime - 1, 0, 1e-10);
  std::printf("Hertz N=%zu: K %.6e G %.6e Pa, max |C - C_fd| / max |C| = %.2e\n", E.particles, E.K, E.G,
              max_abs(E.C - Cfd) / max_abs(E.C));
}

TEST(ElasticTensor, LinearResponseAgainstRelaxedPerturbations) {
  // The box strained along its axes and relaxed again by the run's own relaxation (FIRE to
  // 1e-9 here): the normal block C_ab (a, b <= 3), K and the pure-shear G against the linear
  // response. At this strain no contact opens or closes: they agree to a few 1e-5 (measured),
  // asserted to 1e-3.
  const Snapshot s = jammed_packing(100, 100, 0.7, 0.70, 11);
  const ElasticTensor E = linear_elastic_tensor(s);
  ASSERT_TRUE(E.ok) << E.message;
  RunConfig cfg = parse_config("[protocol]\nrelax_force_tol = 1e-9\n");
  const nlohmann::json p = elastic_perturbation(cfg, s, 1e-6);
  ASSERT_TRUE(p["ok"].get<bool>()) << p.dump();
  double dmax = 0.0;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) dmax = std::max(dmax, std::abs(p["C_normal"][a][b].get<double>() - E.C(a, b)));
  const double rK = p["K_volumetric"].get<double>() / E.K - 1;
  const double rKu = p["K_uniaxial"].get<double>() / E.K - 1;
  const double rG = p["G_pure_shear"].get<double>() / E.G_pure_shear - 1;
  const double rGu = p["G_pure_shear_uniaxial"].get<double>() / E.G_pure_shear - 1;
  std::printf("perturbation (strain 1e-6): max |dC_normal| / C11 %.2e, K rel %.2e (uniaxial %.2e), "
              "G_pure_shear rel %.2e (from the normal block %.2e), %.1f s\n",
              dmax / E.C(0, 0), rK, rKu, rG, rGu, p["seconds"].get<double>());
  EXPECT_LT(dmax / E.C(0, 0), 1e-3);
  EXPECT_LT(std::abs(rK), 1e-3);
  EXPECT_LT(std::abs(rKu), 1e-3);
  EXPECT_LT(std::abs(rG), 1e-3);
  EXPECT_LT(std::abs(rGu), 1e-3);
}

TEST(ElasticTensor, RandomPackingIsNearlyIsotropicAndSoftensTowardsJamming) {
  // One bidisperse packing at two pressures: compressed (nu = 0.72) and expanded towards
  // jamming (nu = 0.665, re-relaxed). Disordered: the cubic average is close to isotropic
  // (Zener's ratio near 1) and G/K falls towards jamming (G/K ~ p^(1/2) for the linear law).
  // Near jamming the simple-shear constants C44..C66 of a packing relaxed in a fixed box may be
  // negative (Dagois-Bohy et al., PRL 109, 095703 (2012)), so only G is asserted there.
  const Snapshot hi = jammed_packing(300, 300, 0.7, 0.72, 5);
  System sys(hi);
  const double f = std::cbrt(0.72 / 0.665);
  sys.scale_box({f, f, f});
  FireOptions fo;
  fo.residual_tol = 1e-9;
  ASSERT_TRUE(fire_relax(sys, fo).converged);
  const Snapshot lo = sys.snapshot();
  const ElasticTensor Eh = linear_elastic_tensor(hi), El = linear_elastic_tensor(lo);
  ASSERT_TRUE(Eh.ok) << Eh.message;
  ASSERT_TRUE(El.ok) << El.message;
  std::printf("nu 0.72: p %.3e G/K %.4f zener %.3f anisotropy %.3f; nu 0.665: p %.3e G/K %.4f zener %.3f anisotropy %.3f\n",
              Eh.P, Eh.G / Eh.K, Eh.zener, Eh.anisotropy, El.P, El.G / El.K, El.zener, El.anisotropy);
  EXPECT_LT(El.P, 0.5 * Eh.P);
  EXPECT_LT(El.G / El.K, 0.5 * (Eh.G / Eh.K));
  EXPECT_GT(El.G, 0.0);
  // 600 particles: measured zener 1.05, anisotropy 0.07 (fcc: zener 2, anisotropy 0.21)
  EXPECT_NEAR(Eh.zener, 1.0, 0.15);
  EXPECT_LT(Eh.anisotropy, 0.15);
}
