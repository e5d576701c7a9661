// Pore networks of periodic lattices of touching spheres against the exact holes and throats
// of docs/pores.md (the paper's appendix A), jittered and translated lattices, bidisperse and
// overlapping packings (hidden points), and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "granmix/pores.hpp"

using namespace granmix;

namespace {
const double R = 1.5e-3;  // r_A of the paper, m
const double kTri = 2 / std::sqrt(3.0) - 1;     // triangular throat / R
const double kTet = std::sqrt(1.5) - 1;         // tetrahedral hole / R
const double kOct = std::sqrt(2.0) - 1;         // octahedral hole, square throat / R
const double kCub = std::sqrt(3.0) - 1;         // cubic hole / R

Snapshot lattice(const std::vector<Vec3>& basis, const Vec3& cell, int nx, int ny, int nz,
                 double radius, const Vec3& origin = {}) {
  Snapshot s;
  s.box = Box({cell.x * nx, cell.y * ny, cell.z * nz});
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k)
        for (const auto& b : basis) {
          s.position.push_back(s.box.wrap(origin + Vec3{(i + b.x) * cell.x, (j + b.y) * cell.y, (k + b.z) * cell.z}));
          s.radius.push_back(radius);
          s.species.push_back(0);
        }
  return s;
}
Snapshot sc(int nx, int ny, int nz, double radius = R) {
  return lattice({{0.25, 0.25, 0.25}}, {2 * R, 2 * R, 2 * R}, nx, ny, nz, radius);
}
Snapshot fcc(int nx, int ny, int nz) {
  const double a = 2 * std::sqrt(2.0) * R;
  return lattice({{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}}, {a, a, a}, nx, ny, nz, R,
                 {0.1 * R, 0.2 * R, 0.3 * R});
}
/// hcp (ABAB stacking along z) in its orthorhombic cell a x sqrt3 a x c, a = 2R, c = 2a sqrt(2/3).
Snapshot hcp(int nx, int ny, int nz) {
  const double a = 2 * R, b = std::sqrt(3.0) * a, c = 2 * a * std::sqrt(2.0 / 3.0);
  return lattice({{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 1.0 / 6, 0.5}, {0, 2.0 / 3, 0.5}}, {a, b, c}, nx, ny,
                 nz, R, {0.05 * R, 0.1 * R, 0.15 * R});
}
void jitter(Snapshot& s, double rel, unsigned seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  for (auto& p : s.position) p = s.box.wrap(p + rel * R * Vec3{u(g), u(g), u(g)});
}

std::vector<double> body_radii(const PoreNetwork& n) {
  std::vector<double> r;
  for (const auto& b : n.bodies) r.push_back(b.radius);
  std::sort(r.begin(), r.end());
  return r;
}
std::vector<double> throat_radii(const PoreNetwork& n) {
  std::vector<double> r;
  for (const auto& t : n.throats) r.push_back(t.radius);
  std::sort(r.begin(), r.end());
  return r;
}
double total_void(const PoreNetwork& n) {
  double v = 0;
  for (const auto& b : n.bodies) v += b.void_volume;
  return v;
}
/// Every radius in r equals one of the expected values (times R) within rel; returns the count
/// per expected value.
std::vector<std::size_t> classify(const std::vector<double>& r, const std::vector<double>& expect,
                                  double rel) {
  std::vector<std::size_t> n(expect.size(), 0);
  for (double x : r) {
    bool found = false;
    for (std::size_t k = 0; k < expect.size(); ++k)
      if (std::fabs(x - expect[k] * R) <= rel * expect[k] * R) ++n[k], found = true;
    EXPECT_TRUE(found) << "radius " << x / R << " R is none of the expected values";
  }
  return n;
}

void check_sc(const Snapshot& s, double rel) {
  const auto net = analyze_pores(s);
  const std::size_t N = s.size();
  EXPECT_EQ(net.hidden, 0u);
  EXPECT_EQ(net.cells_without_sphere, 0u);
  ASSERT_EQ(net.bodies.size(), N) << "one cubic hole per sphere";
  ASSERT_EQ(net.throats.size(), 3 * N) << "three square throats per sphere";
  EXPECT_EQ(classify(body_radii(net), {kCub}, rel)[0], N);
  EXPECT_EQ(classify(throat_radii(net), {kOct}, rel)[0], 3 * N);
  const double solid = N * 4.0 / 3 * std::numbers::pi * R * R * R;
  EXPECT_NEAR(total_void(net) / (s.box.volume() - solid), 1, std::max(rel, 1e-12) * 10);
}

void check_close_packed(const Snapshot& s, double rel) {
  const auto net = analyze_pores(s);
  const std::size_t N = s.size();
  EXPECT_EQ(net.hidden, 0u);
  EXPECT_EQ(net.cells_without_sphere, 0u);
  ASSERT_EQ(net.bodies.size(), 3 * N) << "1 octahedral + 2 tetrahedral holes per sphere";
  const auto nb = classify(body_radii(net), {kOct, kTet}, rel);
  EXPECT_EQ(nb[0], N);
  EXPECT_EQ(nb[1], 2 * N);
  ASSERT_EQ(net.throats.size(), 8 * N) << "8 triangular throats per sphere";
  EXPECT_EQ(classify(throat_radii(net), {kTri}, rel)[0], 8 * N);
  const double solid = N * 4.0 / 3 * std::numbers::pi * R * R * R;
  EXPECT_NEAR(total_void(net) / (s.box.volume() - solid), 1, std::max(rel, 1e-12) * 10);
}
}  // namespace

TEST(PoreLattice, SimpleCubicExact) { check_sc(sc(4, 4, 4), 1e-9); }
TEST(PoreLattice, SimpleCubicOrthorhombic) { check_sc(sc(4, 5, 6), 1e-9); }
TEST(PoreLattice, SimpleCubicJittered) {
  auto s = sc(5, 4, 4);
  jitter(s, 1e-6, 1);
  check_sc(s, 1e-4);
}
TEST(PoreLattice, NearDegenerateJitterLevels) {
  // From visible jitter down to rounding noise, slivers of the nearly cospherical cubes and
  // octahedra must neither split nor fuse pores.
  for (double rel : {1e-5, 1e-7, 1e-9, 1e-12, 1e-15}) {
    SCOPED_TRACE(rel);
    auto s = sc(4, 4, 5);
    jitter(s, rel, 10);
    check_sc(s, std::max(1e-9, 100 * rel));
    auto f = fcc(3, 3, 3);
    jitter(f, rel, 11);
    check_close_packed(f, std::max(1e-9, 100 * rel));
  }
  // Coordinates rounded to 7 significant digits, as in a text file.
  auto s = sc(4, 4, 4);
  for (auto& p : s.position)
    for (int d = 0; d < 3; ++d) p[d] = std::stod(std::to_string(p[d] * 1e3).substr(0, 8)) * 1e-3;
  check_sc(s, 1e-5);
}
TEST(PoreLattice, FccExact) { check_close_packed(fcc(3, 3, 3), 1e-9); }
TEST(PoreLattice, FccOrthorhombic) { check_close_packed(fcc(2, 3, 4), 1e-9); }
TEST(PoreLattice, FccJittered) {
  auto s = fcc(3, 3, 3);
  jitter(s, 1e-6, 2);
  check_close_packed(s, 1e-4);
}
TEST(PoreLattice, HcpExactOrthorhombic) { check_close_packed(hcp(4, 2, 2), 1e-9); }
TEST(PoreLattice, HcpJittered) {
  auto s = hcp(4, 3, 2);
  jitter(s, 1e-6, 3);
  check_close_packed(s, 1e-4);
}

TEST(PoreLattice, UnmergedCellsOfFcc) {
  // Without merging every tetrahedron is a body: 2 tetrahedra + 4 from each split octahedron
  // per sphere, and every facet is a throat (2 cells per facet, 4 facets per cell).
  PoreOptions o;
  o.merge = false;
  const auto s = fcc(3, 3, 3);
  const auto net = analyze_pores(s, o);
  EXPECT_EQ(net.cells, 6 * s.size());
  EXPECT_EQ(net.bodies.size(), net.cells);
  EXPECT_EQ(net.throats.size(), 2 * net.cells);
  EXPECT_EQ(net.facets, 2 * net.cells);
}

TEST(PoreLattice, TranslationInvariance) {
  auto s = fcc(3, 3, 3);
  jitter(s, 1e-6, 4);
  const auto a = analyze_pores(s);
  auto t = s;
  for (auto& p : t.position) p = t.box.wrap(p + Vec3{0.37 * R, -1.91 * R, 2.53 * R});
  const auto b = analyze_pores(t);
  const auto ra = body_radii(a), rb = body_radii(b);
  ASSERT_EQ(ra.size(), rb.size());
  for (std::size_t k = 0; k < ra.size(); ++k) EXPECT_NEAR(ra[k], rb[k], 1e-9 * ra[k]);
  const auto ta = throat_radii(a), tb = throat_radii(b);
  ASSERT_EQ(ta.size(), tb.size());
  for (std::size_t k = 0; k < ta.size(); ++k) EXPECT_NEAR(ta[k], tb[k], 1e-9 * ta[k]);
}

TEST(PoreLattice, OverlappingSimpleCubic) {
  // Radii 5% too large: holes shrink by exactly the excess; at 1.5 R the square throats close.
  {
    const auto net = analyze_pores(sc(4, 4, 4, 1.05 * R));
    ASSERT_EQ(net.bodies.size(), 64u);
    for (const auto& b : net.bodies) EXPECT_NEAR(b.radius / R, std::sqrt(3.0) - 1.05, 1e-9);
    ASSERT_EQ(net.throats.size(), 192u);
    for (const auto& t : net.throats) EXPECT_NEAR(t.radius / R, std::sqrt(2.0) - 1.05, 1e-9);
  }
  {
    const auto net = analyze_pores(sc(4, 4, 4, 1.5 * R));
    ASSERT_EQ(net.bodies.size(), 64u);
    for (const auto& b : net.bodies) EXPECT_NEAR(b.radius / R, std::sqrt(3.0) - 1.5, 1e-9);
    for (const auto& t : net.throats) {
      EXPECT_EQ(t.radius, 0);
      EXPECT_FALSE(t.open);
    }
    EXPECT_EQ(fine_access(net, 0.01 * R).throats_passable, 0);
  }
}

TEST(PoreNetworkBidisperse, FinesInCubicHolesAndHiddenFine) {
  auto s = sc(4, 4, 4);
  const std::size_t NA = s.size();
  // A fine of 0.5 r_8 at the centre of every second cube (touching nothing) ...
  for (std::size_t k = 0; k < NA; k += 2) {
    s.position.push_back(s.box.wrap(s.position[k] + Vec3{R, R, R}));
    s.radius.push_back(0.5 * kCub * R);
    s.species.push_back(1);
  }
  // ... and one fine buried inside a coarse sphere: its weighted point is hidden.
  s.position.push_back(s.box.wrap(s.position[5] + Vec3{0.5 * R, 0, 0}));
  s.radius.push_back(0.1 * R);
  s.species.push_back(1);
  const auto hidden_index = std::uint32_t(s.size() - 1);

  PoreOptions coarse;
  coarse.species = PoreSpecies::kCoarse;
  const auto a = analyze_pores(s, coarse);
  EXPECT_EQ(a.particles, NA);
  EXPECT_EQ(a.hidden, 0u);
  EXPECT_EQ(a.bodies.size(), NA);
  for (const auto& b : a.bodies) EXPECT_NEAR(b.radius / R, kCub, 1e-9);

  const auto all = analyze_pores(s);
  EXPECT_EQ(all.particles, s.size());
  ASSERT_EQ(all.hidden, 1u);
  EXPECT_EQ(all.hidden_indices[0], hidden_index);
  // Cubes without a fine keep their cubic hole; cubes with one are split into smaller pores.
  const auto rb = body_radii(all);
  EXPECT_EQ(std::count_if(rb.begin(), rb.end(), [](double r) { return std::fabs(r / R - kCub) < 1e-9; }),
            std::ptrdiff_t(NA / 2));
  EXPECT_GT(all.bodies.size(), NA);
  for (double r : rb) EXPECT_LE(r, kCub * R * (1 + 1e-12));

  // Fine accessibility of the coarse skeleton: every body hosts a fine of r_8, none a larger one.
  EXPECT_DOUBLE_EQ(fine_access(a, kCub * R * (1 - 1e-9)).bodies_hosting, 1.0);
  EXPECT_DOUBLE_EQ(fine_access(a, kCub * R * (1 + 1e-9)).bodies_hosting, 0.0);
  EXPECT_DOUBLE_EQ(fine_access(a, kOct * R * (1 - 1e-9)).throats_passable, 1.0);
  EXPECT_DOUBLE_EQ(fine_access(a, kOct * R * (1 + 1e-9)).throats_passable, 0.0);
}

TEST(PoreNetworkRandom, SmallRandomPackingsAreCertified) {
  // Tiny and small random packings (including heavy overlaps) triangulate, every periodic cell
  // is counted once (checked inside analyze_pores against the box volume), and bodies exist.
  std::mt19937 g(5);
  std::uniform_real_distribution<double> u(0, 1);
  for (int n : {4, 5, 10, 50, 300}) {
    for (int rep = 0; rep < 3; ++rep) {
      Snapshot s;
      const Vec3 L{1e-2, 1.3e-2, 0.8e-2};
      s.box = Box(L);
      const double rmax = 0.2 * 0.8e-2;
      for (int i = 0; i < n; ++i) {
        s.position.push_back({u(g) * L.x, u(g) * L.y, u(g) * L.z});
        s.radius.push_back(rmax * (0.2 + 0.8 * u(g)));
        s.species.push_back(i % 3 == 0 ? 1 : 0);
      }
      const auto net = analyze_pores(s);
      EXPECT_GT(net.cells, 0u);
      EXPECT_GE(net.bodies.size(), 1u);
      EXPECT_LE(net.hidden, std::size_t(n));
      double cv = 0;
      for (const auto& b : net.bodies) cv += b.cell_volume;
      EXPECT_NEAR(cv / s.box.volume(), 1, 1e-9);
      EXPECT_EQ(net.facets, 2 * net.cells);
    }
  }
}

TEST(PoreNetworkRandom, VoidVolumeOfNonOverlappingPacking) {
  // Random sequential addition of non-overlapping bidisperse spheres: the solid angles around
  // each vertex add up to 4 pi, so the void volumes add up to V - sum 4/3 pi r^3 exactly even
  // where a sphere pokes out of a tetrahedron. Every facet is shared by two cells.
  std::mt19937 g(9);
  std::uniform_real_distribution<double> u(0, 1);
  Snapshot s;
  const Vec3 L{1.2e-2, 1e-2, 1.1e-2};
  s.box = Box(L);
  double solid = 0;
  for (int i = 0; i < 600 && s.size() < 400; ++i) {
    const double r = (s.size() % 2 ? 0.3 : 1.0) * 1e-3;
    const Vec3 p{u(g) * L.x, u(g) * L.y, u(g) * L.z};
    bool ok = true;
    for (std::size_t j = 0; j < s.size() && ok; ++j)
      ok = norm(s.box.minimum_image(p - s.position[j])) > r + s.radius[j];
    if (!ok) continue;
    s.position.push_back(p), s.radius.push_back(r), s.species.push_back(r < 1e-3 ? 1 : 0);
    solid += 4.0 / 3 * std::numbers::pi * r * r * r;
  }
  const auto net = analyze_pores(s);
  EXPECT_EQ(net.hidden, 0u);
  EXPECT_EQ(net.facets, 2 * net.cells);
  EXPECT_NEAR(total_void(net) / (s.box.volume() - solid), 1, 1e-10);
  for (const auto& t : net.throats) EXPECT_NE(t.body[0], t.body[1]);
  // No overlaps: every body and throat is open.
  EXPECT_EQ(net.closed_bodies, 0u);
  for (const auto& b : net.bodies) EXPECT_GT(b.radius, 0);
  for (const auto& t : net.throats) EXPECT_GT(t.radius, 0);
  // Every body sphere lies in the void and touches a particle (brute force over all).
  for (const auto& b : net.bodies) {
    double clear = 1e300;
    for (std::size_t j = 0; j < s.size(); ++j)
      clear = std::min(clear, norm(s.box.minimum_image(b.centre - s.position[j])) - s.radius[j]);
    EXPECT_NEAR(clear, b.radius, 1e-9 * b.radius);
  }
}

TEST(PoreNetworkRandom, ThinStartingShellIsWidened) {
  PoreOptions o;
  o.shell = 0.2 * R;
  const auto net = analyze_pores(fcc(3, 3, 3), o);
  EXPECT_GT(net.attempts, 1);
  EXPECT_EQ(net.bodies.size(), 3 * 108u);
}

TEST(PoreStats, QuantilesAndHistogram) {
  const auto st = radius_stats({4, 1, 3, 2, 5});
  EXPECT_EQ(st.count, 5u);
  EXPECT_DOUBLE_EQ(st.mean, 3);
  EXPECT_DOUBLE_EQ(st.q50, 3);
  EXPECT_DOUBLE_EQ(st.q25, 2);
  EXPECT_DOUBLE_EQ(st.q10, 1.4);
  const auto net = analyze_pores(fcc(2, 2, 2));
  const auto h = body_histogram(net, 10);
  ASSERT_EQ(h.edges.size(), 11u);
  double sn = 0, sv = 0;
  for (double x : h.number) sn += x;
  for (double x : h.volume) sv += x;
  EXPECT_NEAR(sn, 1, 1e-12);
  EXPECT_NEAR(sv, 1, 1e-12);
  EXPECT_NEAR(h.number.back(), 1.0 / 3, 1e-12);  // the octahedral holes are the largest
}

TEST(PoreErrors, BadInput) {
  auto s = sc(4, 4, 4);
  s.position.resize(3), s.radius.resize(3), s.species.resize(3);
  EXPECT_THROW(
      {
        try {
          analyze_pores(s);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("too few particles"), std::string::npos);
          throw;
        }
      },
      std::invalid_argument);
  auto fines = sc(4, 4, 4);
  for (auto& sp : fines.species) sp = 1;
  PoreOptions coarse;
  coarse.species = PoreSpecies::kCoarse;
  try {
    analyze_pores(fines, coarse);
    ADD_FAILURE() << "no species A must fail";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("species A"), std::string::npos);
  }
  auto big = sc(4, 4, 4);
  big.radius[7] = big.box.min_length() / 4;
  try {
    analyze_pores(big);
    ADD_FAILURE() << "r >= L/4 must fail";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("too large for the box"), std::string::npos);
  }
  EXPECT_THROW(parse_pore_species("B"), std::invalid_argument);
  EXPECT_EQ(parse_pore_species("A"), PoreSpecies::kCoarse);
  EXPECT_EQ(parse_pore_species("all"), PoreSpecies::kAll);
}
