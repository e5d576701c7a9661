// analyze_static on lattices whose every number is known by hand (docs/analysis.md).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>

#include "granmix/analysis.hpp"
#include "granmix/detector.hpp"
#include "granmix/theory.hpp"

using namespace granmix;

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double R = 1.0e-3;      // lattice half-spacing (m)
constexpr double RA = 1.001 * R;  // slightly overlapping A spheres
constexpr double K = 5.0e8;

double vol(double r) { return 4.0 / 3.0 * kPi * r * r * r; }

std::vector<Contact> contacts_of(const Snapshot& s, const std::string& det = "hgrid") {
  auto d = make_detector(det);
  return find_contacts(*d, s.box, s.position, s.radius);
}
StaticAnalysis run(const Snapshot& s) { return analyze_static(s, contacts_of(s)); }

void add(Snapshot& s, Vec3 x, double r, int species) {
  s.position.push_back(s.box.wrap(x));
  s.radius.push_back(r);
  s.species.push_back(species);
}

/// n^3 simple cubic lattice, spacing 2R, fully periodic.
Snapshot simple_cubic(int n) {
  Snapshot s;
  s.box = Box({2 * R * n, 2 * R * n, 2 * R * n});
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) add(s, {(2 * i + 1) * R, (2 * j + 1) * R, (2 * k + 1) * R}, RA, 0);
  return s;
}

void expect_symmetric(const Tensor3& t, double tol) {
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(t[a][b], t[b][a], tol);
}
}  // namespace

TEST(StaticAnalysis, SimpleCubicLattice) {
  const Snapshot s = simple_cubic(4);
  const auto a = run(s);
  const std::size_t N = 64;
  const double V = std::pow(8 * R, 3);
  const double l = 2 * R, delta = 2 * RA - 2 * R;
  EXPECT_EQ(a.N, N);
  EXPECT_EQ(a.N4, N);
  EXPECT_EQ(a.N_A, N);
  EXPECT_EQ(a.N_B, 0u);
  EXPECT_EQ(a.contacts, 3 * N);
  EXPECT_EQ(a.M, 6 * N);
  EXPECT_EQ(a.M4, 6 * N);
  EXPECT_DOUBLE_EQ(a.C, 6.0);
  EXPECT_DOUBLE_EQ(a.C_star, 6.0);
  EXPECT_DOUBLE_EQ(a.C_star_A, 6.0);
  EXPECT_TRUE(std::isnan(a.C_star_B));
  EXPECT_TRUE(std::isnan(a.chi));
  const double nu = N * vol(RA) / V;
  EXPECT_NEAR(a.nu, nu, 1e-14);
  EXPECT_NEAR(a.nu_star, nu, 1e-14);
  // all particles have 6 contacts: F_v = 6 nu exactly
  EXPECT_NEAR(a.Fv, 6 * a.nu, 1e-13);
  EXPECT_NEAR(a.FvT, 6 * a.nu, 1e-13);
  EXPECT_NEAR(a.g3, 1.0, 1e-13);
  // only x, y, z contacts: fabric diagonal Fv/3, no off-diagonal part
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(a.fabric[d][d], a.Fv / 3, 1e-13);
  EXPECT_NEAR(a.fabric[0][1], 0.0, 1e-15);
  // P = (1/V) * N * 3 contacts * l * k delta / 3
  const double P = N * 3.0 * l * K * delta / (3.0 * V);
  EXPECT_NEAR(a.P / P, 1.0, 1e-10);
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(a.sigma[d][d] / P, 1.0, 1e-10);
  EXPECT_NEAR(a.sigma[0][1], 0.0, 1e-6 * P);
  EXPECT_NEAR(a.P_type[0], a.P, 1e-9 * P);
  EXPECT_EQ(a.P_type[1], 0.0);
  EXPECT_EQ(a.P_type[2], 0.0);
  EXPECT_NEAR(a.p_n / (2 * RA * P / K), 1.0, 1e-10);
  EXPECT_NEAR(a.p / (2 * RA * P / K), 1.0, 1e-10);
  EXPECT_NEAR(a.mean_r, RA, 1e-16);
  EXPECT_NEAR(a.O1, 1.0, 1e-13);
  EXPECT_NEAR(a.O2, 1.0, 1e-13);
  EXPECT_NEAR(a.mean_l / l, 1.0, 1e-12);
  EXPECT_NEAR(a.mean_delta / delta, 1.0, 1e-9);
  EXPECT_NEAR(a.term_fluct, 0.0, 1e-12);
  EXPECT_NEAR(a.term_mean / (RA * l * delta / (RA * RA * RA)), 1.0, 1e-9);
  // equal overlaps and radii: g_p = b_p = 1 (Eq. pfinaleqn1), space angle of equal spheres
  EXPECT_NEAR(a.g_p, 1.0, 1e-12);
  EXPECT_NEAR(a.b_p, 1.0, 1e-9);
  EXPECT_NEAR(a.g_p_contacts, 1.0, 1e-12);
  EXPECT_NEAR(a.Omega_A, 2 * kPi * (1 - std::sqrt(3.0) / 2), 1e-14);
  EXPECT_NEAR(a.cs_A, theory::lambda_exact(), 1e-14);
}

TEST(StaticAnalysis, SameResultWithEveryDetector) {
  const Snapshot s = simple_cubic(4);
  const auto a = analyze_static(s, contacts_of(s, "brute"));
  for (const char* d : {"cells", "hgrid", "hgrid-topdown"}) {
    const auto b = analyze_static(s, d);
    EXPECT_EQ(a.M, b.M) << d;
    EXPECT_EQ(a.M4, b.M4) << d;
    EXPECT_DOUBLE_EQ(a.P, b.P) << d;
  }
}

TEST(StaticAnalysis, FccLattice) {
  // 3x3x3 conventional cells, a = 2 sqrt(2) R: nearest neighbours at 2R, 12 of them
  const int n = 3;
  const double a0 = 2 * std::sqrt(2.0) * R;
  Snapshot s;
  s.box = Box({n * a0, n * a0, n * a0});
  const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (const auto& b : basis) add(s, {(i + b.x + 0.25) * a0, (j + b.y + 0.25) * a0, (k + b.z + 0.25) * a0}, RA, 0);
  const auto a = run(s);
  const std::size_t N = 4 * n * n * n;
  const double V = s.box.volume(), l = 2 * R, delta = 2 * RA - 2 * R;
  EXPECT_EQ(a.N4, N);
  EXPECT_EQ(a.M, 12 * N);
  EXPECT_DOUBLE_EQ(a.C_star, 12.0);
  EXPECT_NEAR(a.Fv, 12 * a.nu, 1e-13);
  EXPECT_NEAR(a.nu, N * vol(RA) / V, 1e-14);
  // 6 N pairs, each l k delta: P = 6 N l k delta / (3 V), isotropic
  const double P = 6.0 * N * l * K * delta / (3.0 * V);
  EXPECT_NEAR(a.P / P, 1.0, 1e-10);
  for (int d = 0; d < 3; ++d) {
    EXPECT_NEAR(a.sigma[d][d] / P, 1.0, 1e-9);
    EXPECT_NEAR(a.fabric[d][d], a.Fv / 3, 1e-12);
    for (int e = 0; e < 3; ++e)
      if (d != e) {
        EXPECT_NEAR(a.sigma[d][e], 0.0, 1e-9 * P);
        EXPECT_NEAR(a.fabric[d][e], 0.0, 1e-12);
      }
  }
}

namespace {
/// Slab of 4x4x3 A (periodic in x, y; free above), with a strip of 2x4 B of the same size on
/// top continuing the lattice: each strip particle has 2 in-row + 1 cross-row + 1 below = 4.
Snapshot slab_with_strip(bool with_hole) {
  Snapshot s;
  s.box = Box({8 * R, 8 * R, 16 * R});
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 3; ++k) add(s, {(2 * i + 1) * R, (2 * j + 1) * R, (2 * k + 1) * R}, RA, 0);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 2; ++j) {
      if (with_hole && i == 0 && j == 0) continue;
      add(s, {(2 * i + 1) * R, (2 * j + 1) * R, 7 * R}, RA, 1);
    }
  return s;
}
}  // namespace

TEST(StaticAnalysis, StableStripOnSlab) {
  const auto a = run(slab_with_strip(false));
  EXPECT_EQ(a.N, 56u);
  EXPECT_EQ(a.N_B_total, 8u);
  EXPECT_EQ(a.N_B, 8u);
  EXPECT_EQ(a.N4, 56u);
  // slab: 96 in-plane + 32 inter-layer pairs; strip: 8 in-row + 4 cross + 8 below
  EXPECT_EQ(a.contacts, 148u);
  EXPECT_EQ(a.M4, 296u);
  EXPECT_DOUBLE_EQ(a.C_star_B, 4.0);
}

TEST(StaticAnalysis, RattlerCascade) {
  // One strip particle missing: its 3 strip neighbours drop to 3 contacts (removed in the first
  // pass), then the remaining 4 drop to 3 in turn: the whole strip is rattlers.
  const auto a = run(slab_with_strip(true));
  EXPECT_EQ(a.N, 55u);
  EXPECT_EQ(a.N_B_total, 7u);
  EXPECT_EQ(a.N_B, 0u);  // a single-pass removal would keep 4
  EXPECT_EQ(a.N_A, 48u);
  EXPECT_EQ(a.N4, 48u);
  // contacts: slab 128 pairs + strip 2 + 4 in-row + 3 cross + 7 below
  EXPECT_EQ(a.contacts, 144u);
  EXPECT_EQ(a.M, 288u);
  EXPECT_EQ(a.M4, 256u);
  EXPECT_NEAR(a.C_star, 256.0 / 48.0, 1e-14);
  EXPECT_NEAR(a.C, 288.0 / 55.0, 1e-14);
  EXPECT_EQ(a.stable_contacts.size(), 55u);
  for (std::size_t i = 48; i < 55; ++i) {
    EXPECT_EQ(a.non_rattler[i], 0) << i;
    EXPECT_EQ(a.stable_contacts[i], 0u) << i;
  }
  // rattlers still carry (weak) contacts: P counts them, P4 does not; FvT > Fv
  EXPECT_GT(a.P, a.P4);
  EXPECT_GT(a.FvT, a.Fv);
  EXPECT_NEAR(a.nu_star, 48 * vol(RA) / a.volume, 1e-14);
  EXPECT_NEAR(a.P_type[0] + a.P_type[1] + a.P_type[2], a.P, 1e-12 * a.P);
  EXPECT_GT(a.P_type[1], 0.0);  // strip on slab: AB contacts
  EXPECT_GT(a.P_type[2], 0.0);  // strip in-row: BB contacts
}

TEST(StaticAnalysis, NoNetwork) {
  auto s = slab_with_strip(true);
  s.position.resize(3);  // one column of 3 slab particles: at most 2 contacts each
  s.radius.resize(s.position.size());
  s.species.resize(s.position.size());
  const auto a = run(s);
  EXPECT_EQ(a.N4, 0u);
  EXPECT_EQ(a.C_star, 0.0);
  EXPECT_EQ(a.nu_star, 0.0);
  EXPECT_EQ(a.Fv, 0.0);
  EXPECT_TRUE(std::isnan(a.mean_r));
  const auto j = to_json_object(a);
  EXPECT_TRUE(j["mean_r"].is_null());
}

namespace {
constexpr double RB = 0.74 * R;  // cube-centre B: overlaps its 8 corners, sqrt(3) R apart
/// CsCl-like: 4^3 simple cubic A and one B in every cubic hole.
Snapshot cscl() {
  Snapshot s = simple_cubic(4);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) add(s, {(2 * i + 2) * R, (2 * j + 2) * R, (2 * k + 2) * R}, RB, 1);
  return s;
}
}  // namespace

TEST(StaticAnalysis, BidisperseCsClLattice) {
  const Snapshot s = cscl();
  const auto a = run(s);
  const double V = s.box.volume();
  EXPECT_EQ(a.N_A, 64u);
  EXPECT_EQ(a.N_B, 64u);
  EXPECT_EQ(a.contacts, 192u + 512u);
  EXPECT_EQ(a.M4, 1408u);
  EXPECT_DOUBLE_EQ(a.C_star, 11.0);
  EXPECT_DOUBLE_EQ(a.C_star_A, 14.0);
  EXPECT_DOUBLE_EQ(a.C_star_B, 8.0);
  EXPECT_NEAR(a.r_A, RA, 1e-17);
  EXPECT_NEAR(a.r_B, RB, 1e-17);
  // moments and O1, O2 (Eq. o1o2eqn) against the closed bidisperse forms
  const theory::Moments m = theory::bidisperse_moments(RA, RB, 0.5);
  EXPECT_NEAR(a.mean_r / m.r1, 1, 1e-14);
  EXPECT_NEAR(a.mean_r2 / m.r2, 1, 1e-14);
  EXPECT_NEAR(a.mean_r3 / m.r3, 1, 1e-14);
  EXPECT_NEAR(a.O1, (0.5 * RA + 0.5 * RB) * (0.5 * RA * RA + 0.5 * RB * RB) / (0.5 * std::pow(RA, 3) + 0.5 * std::pow(RB, 3)),
              1e-13);
  EXPECT_NEAR(a.O1, theory::O1T(0.5, RB / RA), 1e-13);
  EXPECT_NEAR(a.O2, theory::O2T(0.5, RB / RA), 1e-13);
  // fabric and volume fraction by hand
  EXPECT_NEAR(a.Fv, (64 * vol(RA) * 14 + 64 * vol(RB) * 8) / V, 1e-13);
  EXPECT_NEAR(a.nu_star, 64 * (vol(RA) + vol(RB)) / V, 1e-14);
  // appendix B: with the measured chi, Eq. g_3defnbi2 reproduces Fv = g_3 nu* C* exactly, and
  // with one C per species, Eq. g_pdefnbi2 (fixed) equals the C_p^2-weighted measurement
  const double chi = a.Omega_B * 8 / (a.Omega_A * 14);
  EXPECT_NEAR(a.chi, chi, 1e-14);
  EXPECT_NEAR(a.Omega_A, theory::Omega(RA, a.mean_r), 1e-15);
  const theory::Bidisperse bd{RA, RB, 0.5};
  EXPECT_NEAR(a.g3, theory::g3(bd, a.chi), 1e-12);
  EXPECT_NEAR(a.Fv, theory::fv_predict(theory::g3(bd, a.chi), a.nu_star, a.C_star), 1e-12);
  EXPECT_NEAR(a.g_p_contacts, theory::g_p(bd, a.chi), 1e-12);
  // stress split by contact type, by hand
  const double lab = std::sqrt(3.0) * R, dab = RA + RB - lab;
  const double lAA = 2 * R, dAA = 2 * RA - 2 * R;
  EXPECT_NEAR(a.P_type[0] / (192 * lAA * K * dAA / (3 * V)), 1, 1e-9);
  EXPECT_NEAR(a.P_type[1] / (512 * lab * K * dab / (3 * V)), 1, 1e-9);
  EXPECT_EQ(a.P_type[2], 0.0);
  EXPECT_NEAR(a.P, a.P_type[0] + a.P_type[1], 1e-12 * a.P);
  EXPECT_NEAR(a.p_n, 2 * RA * a.P / K, 1e-12 * a.p_n);
  EXPECT_NEAR(a.p, 2 * a.mean_r * a.P / K, 1e-12 * a.p);
  // sigma is isotropic for the cubic symmetry
  for (int d = 0; d < 3; ++d) EXPECT_NEAR(a.sigma[d][d] / a.P, 1, 1e-9);
}

TEST(StaticAnalysis, BidisperseWithRattlersTotalMoments) {
  // slab of 4x4x4 A (free in z), B in the 16 cube centres of the middle layer (8 contacts
  // each), and 8 B of the same radius floating in the empty part: rattlers
  Snapshot s;
  s.box = Box({8 * R, 8 * R, 20 * R});
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) add(s, {(2 * i + 1) * R, (2 * j + 1) * R, (2 * k + 1) * R}, RA, 0);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) add(s, {(2 * i + 2) * R, (2 * j + 2) * R, 4 * R}, RB, 1);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 2; ++j) add(s, {(2 * i + 1) * R, (4 * j + 1) * R, 14 * R}, RB, 1);
  const auto a = run(s);
  EXPECT_EQ(a.N_A_total, 64u);
  EXPECT_EQ(a.N_B_total, 24u);
  EXPECT_EQ(a.N_A, 64u);
  EXPECT_EQ(a.N_B, 16u);
  const double beta = 24.0 / 88.0;
  EXPECT_DOUBLE_EQ(a.beta, beta);
  EXPECT_NEAR(a.f_B, 16.0 / 80.0, 1e-15);
  // AA: 4 layers x 32 in-plane + 3 x 16 between layers; AB: 16 x 8
  EXPECT_EQ(a.contacts, 176u + 128u);
  EXPECT_EQ(a.M4, 2u * 304u);
  // all particles: Eq. o1o2eqnfull (third moment corrected) with beta = N_B^T/N^T
  EXPECT_NEAR(a.O1T, theory::O1T(beta, RB / RA), 1e-13);
  EXPECT_NEAR(a.O2T, theory::O2T(beta, RB / RA), 1e-13);
  EXPECT_NEAR(a.mean_r3_T, (1 - beta) * std::pow(RA, 3) + beta * std::pow(RB, 3), 1e-22);
  // non-rattlers only: f_B = 1/5
  EXPECT_NEAR(a.O1, theory::O1(theory::bidisperse_moments(RA, RB, 0.2)), 1e-13);
  EXPECT_NEAR(a.O2, theory::O2(theory::bidisperse_moments(RA, RB, 0.2)), 1e-13);
  EXPECT_GT(a.O1, a.O1T);
  EXPECT_NEAR(a.nu_star, (64 * vol(RA) + 16 * vol(RB)) / a.volume, 1e-14);
  EXPECT_NEAR(a.nu - a.nu_star, 8 * vol(RB) / a.volume, 1e-14);
  EXPECT_NEAR(a.Fv, a.FvT, 1e-14);  // the floating rattlers have no contacts
}

TEST(StaticAnalysis, RandomDensePackingIdentities) {
  // random overlapping bidisperse configuration: identities that hold for any state
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  Snapshot s;
  const double L = 12 * R;
  s.box = Box({L, L * 1.1, L * 0.9});
  for (int i = 0; i < 220; ++i) add(s, {u(rng) * L, u(rng) * L * 1.1, u(rng) * L * 0.9}, R, 0);
  for (int i = 0; i < 400; ++i) add(s, {u(rng) * L, u(rng) * L * 1.1, u(rng) * L * 0.9}, 0.45 * R, 1);
  const auto c = contacts_of(s);
  const auto a = analyze_static(s, c);
  ASSERT_GT(a.N_A, 10u);
  ASSERT_GT(a.N_B, 10u);
  ASSERT_LT(a.N4, a.N);
  const double P = std::abs(a.P);
  expect_symmetric(a.sigma, 1e-12 * P);
  expect_symmetric(a.fabric, 1e-14);
  EXPECT_NEAR(a.P_type[0] + a.P_type[1] + a.P_type[2], a.P, 1e-12 * P);
  EXPECT_NEAR(a.fabric[0][0] + a.fabric[1][1] + a.fabric[2][2], a.Fv, 1e-12 * a.Fv);
  EXPECT_NEAR(a.fabric_T[0][0] + a.fabric_T[1][1] + a.fabric_T[2][2], a.FvT, 1e-12 * a.FvT);
  EXPECT_EQ(a.M, 2 * c.size());
  // Eq. stresseqmodify over the M4 contacts, with C* = M4/N4 counting each contact twice:
  // p4 = C* nu*/(4 pi) (<r><l><delta>/<r^3> + <r><l'delta'>/<r^3>)
  EXPECT_NEAR(a.p4, a.C_star * a.nu_star / (4 * kPi) * (a.term_mean + a.term_fluct), 1e-10 * a.p4);
  // Eq. stresseqmodify3 (appendix C), exact for l = r_i + r_j - delta
  EXPECT_NEAR(a.p4, theory::p_from_overlaps(a.nu_star, a.C_star, a.mean_Delta, a.g_p, a.b_p), 1e-10 * a.p4);
  // Eq. g_3defnbi2 with the measured chi is Fv / (nu* C*) (appendix B)
  EXPECT_NEAR(a.g3, theory::g3({a.r_A, a.r_B, a.f_B}, a.chi), 1e-12);
  // per-particle arrays agree with the counts
  std::size_t sum = 0, sum4 = 0, nr = 0;
  for (std::size_t i = 0; i < a.N; ++i) {
    sum += a.contacts_per_particle[i];
    sum4 += a.stable_contacts[i];
    nr += a.non_rattler[i];
    if (a.non_rattler[i]) {
      EXPECT_GE(a.stable_contacts[i], 4u);
    }
  }
  EXPECT_EQ(sum, a.M);
  EXPECT_EQ(sum4, a.M4);
  EXPECT_EQ(nr, a.N4);
  // stiffness option and the elastic force law: P scales with k
  AnalysisOptions o;
  o.stiffness = 2 * K;
  o.per_particle = false;
  const auto b = analyze_static(s, c, o);
  EXPECT_NEAR(b.P, 2 * a.P, 1e-12 * P);
  EXPECT_NEAR(b.p_n, a.p_n, 1e-12 * a.p_n);
  EXPECT_TRUE(b.non_rattler.empty());
}

TEST(StaticAnalysis, RejectsBadContacts) {
  const Snapshot s = simple_cubic(2);
  std::vector<Contact> c{{0, 9, 1e-6}};
  EXPECT_THROW(analyze_static(s, c), std::invalid_argument);
  c = {{0, 1, -1e-6}};
  EXPECT_THROW(analyze_static(s, c), std::invalid_argument);
}

TEST(StaticAnalysis, JsonHasTheContractKeys) {
  const auto a = run(simple_cubic(4));
  const nlohmann::json j = a;
  for (const char* k : {"N", "N_A", "N_B", "N_A_total", "N_B_total", "N4", "M", "M4", "C", "C_star", "nu", "nu_star",
                        "Fv", "FvT", "P", "p_n", "p", "mean_r", "O1", "O2", "P_AA", "P_AB", "P_BB", "sigma", "chi",
                        "term_mean", "term_fluct", "mean_Delta", "C_star_A", "C_star_B"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["M"].get<std::size_t>(), 384u);
  EXPECT_DOUBLE_EQ(j["C_star"].get<double>(), 6.0);
  EXPECT_TRUE(j["chi"].is_null());  // no B: NaN -> null
  EXPECT_FALSE(j.contains("non_rattler"));
  EXPECT_EQ(to_json_object(a, true)["non_rattler"].size(), 64u);
  EXPECT_DOUBLE_EQ(j["sigma"][1][1].get<double>(), a.sigma[1][1]);
}

TEST(StaticAnalysis, PerContactTypeWithAndWithoutRattlers) {
  // the slab of BidisperseWithRattlersTotalMoments (64 A, 16 B in its middle layer), and three B
  // rattlers with contacts: one on the top layer (touching one A) and a pair touching each other
  Snapshot s;
  s.box = Box({8 * R, 8 * R, 20 * R});
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) add(s, {(2 * i + 1) * R, (2 * j + 1) * R, (2 * k + 1) * R}, RA, 0);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) add(s, {(2 * i + 2) * R, (2 * j + 2) * R, 4 * R}, RB, 1);
  add(s, {R, R, 7 * R + RA + RB - 0.01 * R}, RB, 1);
  add(s, {R, 5 * R, 14 * R}, RB, 1);
  add(s, {R + 1.9 * RB, 5 * R, 14 * R}, RB, 1);
  const auto a = run(s);
  ASSERT_EQ(a.N_B_total, 19u);
  ASSERT_EQ(a.N_B, 16u);
  // AA: 4 layers x 32 + 3 x 16; AB: 16 x 8 and the rattler on top; BB: the pair
  EXPECT_EQ(a.contacts_type, (std::array<std::size_t, 3>{176, 129, 1}));
  EXPECT_EQ(a.contacts4_type, (std::array<std::size_t, 3>{176, 128, 0}));
  EXPECT_DOUBLE_EQ(a.C_AA, 2.0 * 176 / 64);
  EXPECT_DOUBLE_EQ(a.C_AB, 129.0 / 64);
  EXPECT_DOUBLE_EQ(a.C_BA, 129.0 / 19);
  EXPECT_DOUBLE_EQ(a.C_BB, 2.0 / 19);
  EXPECT_DOUBLE_EQ(a.C_star_AA, 2.0 * 176 / 64);
  EXPECT_DOUBLE_EQ(a.C_star_AB, 2.0);
  EXPECT_DOUBLE_EQ(a.C_star_BA, 8.0);
  EXPECT_DOUBLE_EQ(a.C_star_BB, 0.0);
  EXPECT_DOUBLE_EQ(a.C_star_AA + a.C_star_AB, a.C_star_A);
  EXPECT_DOUBLE_EQ(a.C_star_BA + a.C_star_BB, a.C_star_B);
  EXPECT_DOUBLE_EQ(a.network_fraction_A, 1.0);
  EXPECT_DOUBLE_EQ(a.network_fraction_B, 16.0 / 19);
  // partial pressures: the rattlers' contacts count in P_type, not in P4_type
  EXPECT_DOUBLE_EQ(a.P4_type[0], a.P_type[0]);
  EXPECT_LT(a.P4_type[1], a.P_type[1]);
  const double lab = std::sqrt(3.0) * R, dab = RA + RB - lab;
  EXPECT_NEAR(a.P4_type[1] / (128 * lab * K * dab / (3 * a.volume)), 1, 1e-9);
  EXPECT_EQ(a.P4_type[2], 0.0);
  EXPECT_GT(a.P_type[2], 0.0);
  const double dbb = 2 * RB - 1.9 * RB;
  EXPECT_NEAR(a.P_type[2] / (1.9 * RB * K * dbb / (3 * a.volume)), 1, 1e-9);
  EXPECT_NEAR(a.P4_type[0] + a.P4_type[1] + a.P4_type[2], a.P4, 1e-12 * a.P4);
  // in the JSON under their names
  const nlohmann::json j = to_json_object(a);
  EXPECT_EQ(j["contacts_AB"], 129);
  EXPECT_EQ(j["contacts4_AB"], 128);
  EXPECT_DOUBLE_EQ(j["C_star_BA"].get<double>(), 8.0);
  EXPECT_DOUBLE_EQ(j["network_fraction_B"].get<double>(), 16.0 / 19);
  EXPECT_DOUBLE_EQ(j["P4_AB"].get<double>(), a.P4_type[1]);
  // a monodisperse packing: the B quantities are NaN (null), not 0
  const auto mono = to_json_object(run(simple_cubic(4)));
  EXPECT_TRUE(mono["C_BB"].is_null());
  EXPECT_TRUE(mono["network_fraction_B"].is_null());
  EXPECT_DOUBLE_EQ(mono["C_star_AA"].get<double>(), 6.0);
}
