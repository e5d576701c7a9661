// Detection correctness, Cabana-style: every detector against an O(N^2) pair list built here,
// on random bidisperse and polydisperse packings (overlaps allowed: the detectors do not care),
// special positions (faces, edges, corners, cell boundaries), tiny and orthorhombic boxes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <tuple>

#include "granmix/detector.hpp"
#include "support/packing.hpp"

using namespace granmix;
using namespace granmix::testing;

namespace {

/// Every detector make_detector knows, so that a new one is tested here without listing it.
const std::vector<std::string>& kDetectors = detector_names();

/// The named detectors plus hierarchical grids with many narrow levels (level ratio 1.3), so
/// that polydisperse packings exercise level boundaries inside one species.
std::unique_ptr<Detector> detector(const std::string& name) {
  if (name == "hgrid-narrow" || name == "hgrid-narrow-topdown") {
    HGridOptions o;
    o.max_level_ratio = 1.3;
    if (name == "hgrid-narrow-topdown") o.cross_level = HGridOptions::CrossLevel::kCoarserToFiner;
    return make_hgrid_detector(o);
  }
  return make_detector(name);
}
const std::vector<std::string> kAllDetectors = [] {
  std::vector<std::string> v = detector_names();
  v.insert(v.end(), {"hgrid-narrow", "hgrid-narrow-topdown"});
  return v;
}();

double min_radius(const Snapshot& s) { return *std::min_element(s.radius.begin(), s.radius.end()); }

/// The reference answers for one snapshot: pair sets at three skins and the contacts.
struct Reference {
  std::vector<double> skins;
  std::vector<PairSet> pairs;
  PairSet contacts;
  std::vector<double> overlaps;
  explicit Reference(const Snapshot& s) {
    // the widest skin the minimum-image condition allows (2 r_max + skin < L_min / 2), and less
    const double rmax = *std::max_element(s.radius.begin(), s.radius.end());
    const double widest = 0.95 * (0.5 * s.box.min_length() - 2 * rmax);
    if (!(widest > 0)) throw std::logic_error("test packing violates the minimum-image condition");
    skins = {0.0, std::min(0.4 * min_radius(s), widest), std::min(0.5 * rmax, widest)};
    for (double skin : skins) pairs.push_back(reference_pairs(s.box, s.position, s.radius, skin));
    for (auto [i, j] : pairs[0]) {
      const double d = std::sqrt(norm2(ref_minimum_image(s.box.lengths(), s.position[i] - s.position[j])));
      if (s.radius[i] + s.radius[j] - d > 0) {
        contacts.emplace_back(i, j);
        overlaps.push_back(s.radius[i] + s.radius[j] - d);
      }
    }
  }
};

/// Checks one detector on one snapshot at skin 0 and at positive skins: identical pair sets,
/// no duplicates or self pairs, and identical contacts and overlaps (find_contacts).
void expect_same_as_reference(const std::string& det_name, const Snapshot& s, const Reference& ref,
                              const std::string& what) {
  SCOPED_TRACE(what + " detector=" + det_name);
  auto det = detector(det_name);
  for (std::size_t k = 0; k < ref.skins.size(); ++k) {
    SCOPED_TRACE("skin=" + std::to_string(ref.skins[k]));
    std::vector<Pair> got;
    det->find_pairs(s.box, s.position, s.radius, ref.skins[k], got);
    for (const auto& p : got) ASSERT_NE(p.i, p.j) << "self pair";
    const PairSet have = normalized(got);
    const auto dup = std::adjacent_find(have.begin(), have.end());
    EXPECT_TRUE(dup == have.end()) << "duplicate pair (" << dup->first << "," << dup->second << ")";
    const PairSet miss = missing_from(have, ref.pairs[k]);
    const PairSet extra = missing_from(ref.pairs[k], have);
    EXPECT_TRUE(miss.empty()) << "missed " << describe(miss);
    EXPECT_TRUE(extra.empty()) << "spurious " << describe(extra);
  }
  const auto got = find_contacts(*det, s.box, s.position, s.radius);
  ASSERT_EQ(got.size(), ref.contacts.size());
  for (std::size_t k = 0; k < got.size(); ++k) {
    ASSERT_LT(got[k].i, got[k].j);
    if (k > 0) {
      ASSERT_TRUE(got[k - 1].i < got[k].i || (got[k - 1].i == got[k].i && got[k - 1].j < got[k].j));
    }
    EXPECT_EQ(std::make_pair(got[k].i, got[k].j), ref.contacts[k]);
    EXPECT_DOUBLE_EQ(got[k].overlap, ref.overlaps[k]);
  }
}

void expect_all_detectors_agree(const Snapshot& s, const std::string& what) {
  const Reference ref(s);
  for (const auto& d : kAllDetectors) expect_same_as_reference(d, s, ref, what);
}

// ---------------------------------------------------------------------------------------------
// Random packings: nu x size ratio x (bidisperse | polydisperse)
class RandomPacking : public ::testing::TestWithParam<std::tuple<double, double, bool>> {};

/// Fines per 150 coarse: enough for the fines to dominate the number of particles at small
/// ratios while the O(N^2) reference stays cheap.
int fines_for(double q) { return q >= 1.0 ? 50 : (q >= 0.5 ? 400 : 1500); }

TEST_P(RandomPacking, AllDetectorsMatchBruteForce) {
  const auto [nu, q, poly] = GetParam();
  PackingSpec spec;
  spec.n_a = 150;
  spec.n_b = fines_for(q);
  spec.size_ratio = q;
  spec.nu = nu;
  spec.polydisperse = poly;
  spec.seed = std::uint64_t(1000 * nu + 100 * q + poly);
  const Snapshot s = random_packing(spec);
  expect_all_detectors_agree(s, "nu=" + std::to_string(nu) + " q=" + std::to_string(q) + (poly ? " poly" : ""));
}

std::string packing_name(const ::testing::TestParamInfo<std::tuple<double, double, bool>>& info) {
  const double nu = std::get<0>(info.param), q = std::get<1>(info.param);
  return "nu" + std::to_string(int(std::lround(nu * 100))) + "_q" + std::to_string(int(std::lround(q * 100))) +
         (std::get<2>(info.param) ? "_poly" : "_bi");
}

INSTANTIATE_TEST_SUITE_P(Detectors, RandomPacking,
                         ::testing::Combine(::testing::Values(0.3, 0.64, 0.82), ::testing::Values(1.0, 0.5, 0.13, 0.05),
                                            ::testing::Bool()),
                         packing_name);

// ---------------------------------------------------------------------------------------------
// Particles exactly on faces, edges and corners (0, L/2, just below L) and on the grid lines
// j L / m that any cell grid of m cells per edge uses.
Snapshot special_positions(const Vec3& L, double q, std::uint64_t seed) {
  Snapshot s;
  s.box = Box(L);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0, 1);
  const double ra = 0.12 * s.box.min_length();  // 2 r + skin stays below L/2
  auto coord = [&](int which, int k) {
    switch (which) {
      case 0: return 0.0;
      case 1: return 0.5 * L[k];
      default: return std::nextafter(L[k], 0.0);
    }
  };
  // 27 positions of coarse particles: every combination of {0, L/2, L-} on the three axes
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c) {
        s.position.push_back({coord(a, 0), coord(b, 1), coord(c, 2)});
        s.radius.push_back(ra * (0.6 + 0.4 * u01(rng)));
        s.species.push_back(0);
      }
  // fines on grid lines j L / m and on the faces
  for (int n = 0; n < 400; ++n) {
    Vec3 p;
    for (int k = 0; k < 3; ++k) {
      const int m = 1 + int(u01(rng) * 24);
      const int j = int(u01(rng) * m);
      const double choice = u01(rng);
      p[k] = choice < 0.45 ? L[k] * j / m : (choice < 0.6 ? coord(int(u01(rng) * 3), k) : u01(rng) * L[k]);
      if (p[k] >= L[k]) p[k] = std::nextafter(L[k], 0.0);
    }
    s.position.push_back(p);
    s.radius.push_back(q * ra * (0.8 + 0.2 * u01(rng)));
    s.species.push_back(1);
  }
  return s;
}

TEST(Detectors, FacesEdgesCornersAndGridLines) {
  const Vec3 boxes[] = {{1e-2, 1e-2, 1e-2}, {1e-2, 1.7e-2, 2.9e-2}, {3e-2, 1e-2, 1.3e-2}};
  int b = 0;
  for (const Vec3& L : boxes)
    for (double q : {1.0, 0.5, 0.13, 0.05}) {
      const Snapshot s = special_positions(L, q, 11 + b++);
      expect_all_detectors_agree(s, "special q=" + std::to_string(q));
    }
}

// ---------------------------------------------------------------------------------------------
// Boxes only 2-3 coarse diameters wide (coarse levels with fewer than 3 cells per edge).
TEST(Detectors, TinyBoxesTwoToThreeCoarseDiameters) {
  int seed = 50;
  for (double width_d : {2.05, 2.2, 2.5, 3.0})
    for (double q : {1.0, 0.5, 0.13, 0.05})
      for (const Vec3 aspect : {Vec3{1, 1, 1}, Vec3{1, 1.3, 2.7}}) {
        const double L = width_d * 2 * kRadiusA;
        Snapshot s;
        s.box = Box(aspect * L);
        std::mt19937_64 rng(seed++);
        std::uniform_real_distribution<double> u01(0, 1);
        const Vec3 Lv = s.box.lengths();
        const int na = 6, nb = q >= 0.5 ? 30 : 600;
        for (int i = 0; i < na + nb; ++i) {
          s.position.push_back({u01(rng) * Lv.x, u01(rng) * Lv.y, u01(rng) * Lv.z});
          s.radius.push_back(i < na ? kRadiusA : q * kRadiusA);
          s.species.push_back(i < na ? 0 : 1);
        }
        expect_all_detectors_agree(s, "tiny box " + std::to_string(width_d) + " d, q=" + std::to_string(q));
      }
}

TEST(Detectors, TooSmallBoxThrows) {
  for (const auto& name : kAllDetectors) {
    SCOPED_TRACE(name);
    auto det = detector(name);
    Snapshot s;
    const double r = 1e-3;
    // 2 r_max + skin must be < L/2: L = 4 r exactly is refused, also with the fines present
    s.box = Box({4 * r, 10 * r, 10 * r});
    s.position = {{0, 0, 0}, {2 * r, 5 * r, 5 * r}, {1e-4, 1e-4, 1e-4}};
    s.radius = {r, r, 0.1 * r};
    std::vector<Pair> out;
    EXPECT_THROW(det->find_pairs(s.box, s.position, s.radius, 0.0, out), std::invalid_argument);
    // legal without skin, refused with a skin that breaks the condition
    s.box = Box({4.4 * r, 10 * r, 10 * r});
    EXPECT_NO_THROW(det->find_pairs(s.box, s.position, s.radius, 0.0, out));
    EXPECT_THROW(det->find_pairs(s.box, s.position, s.radius, 0.25 * r, out), std::invalid_argument);
    EXPECT_THROW(find_contacts(*det, Box({3 * r, 3 * r, 3 * r}), s.position, s.radius), std::invalid_argument);
  }
  EXPECT_THROW(check_minimum_image(Box({1, 1, 1}), 0.25, 0.0), std::invalid_argument);
  EXPECT_NO_THROW(check_minimum_image(Box({1, 1, 1}), 0.24, 0.0));
  EXPECT_THROW(make_detector("octree"), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
TEST(Detectors, NamesAndEmptyInput) {
  // the registered names: the default first, each once, the four detectors of the paper's runs
  ASSERT_FALSE(kDetectors.empty());
  EXPECT_EQ(kDetectors.front(), "hgrid");
  EXPECT_EQ(std::set<std::string>(kDetectors.begin(), kDetectors.end()),
            (std::set<std::string>{"brute", "cells", "hgrid", "hgrid-topdown"}));
  EXPECT_EQ(kDetectors.size(), 4u);
  try {
    make_detector("octree");
    ADD_FAILURE() << "make_detector(\"octree\") did not throw";
  } catch (const std::invalid_argument& e) {
    for (const auto& name : kDetectors)  // the message offers every name
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
  }
  for (const auto& name : kDetectors) {
    auto det = make_detector(name);
    EXPECT_EQ(det->name(), name);
    std::vector<Pair> out{{0, 1}};
    det->find_pairs(Box({1, 1, 1}), {}, {}, 0.0, out);
    EXPECT_TRUE(out.empty());
  }
}

/// A single particle cannot pair with its own periodic image (the box is > 4 r wide).
TEST(Detectors, SingleParticleHasNoPairs) {
  for (const auto& name : kAllDetectors) {
    auto det = detector(name);
    std::vector<Vec3> x{{0, 0, 0}};
    std::vector<double> r{1e-3};
    std::vector<Pair> out;
    det->find_pairs(Box({4.1e-3, 4.1e-3, 4.1e-3}), x, r, 0.0, out);
    EXPECT_TRUE(out.empty()) << name;
  }
}

/// Positions outside [0, L) (e.g. unwrapped trajectories) are periodic images: same pairs.
TEST(Detectors, UnwrappedPositionsGiveTheSamePairs) {
  PackingSpec spec;
  spec.n_a = 100;
  spec.n_b = 800;
  spec.size_ratio = 0.13;
  spec.nu = 0.64;
  spec.seed = 77;
  Snapshot s = random_packing(spec);
  const PairSet want = reference_pairs(s.box, s.position, s.radius, 0.0);
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> shift(-2, 2);
  const Vec3 L = s.box.lengths();
  for (auto& p : s.position) p += Vec3{shift(rng) * L.x, shift(rng) * L.y, shift(rng) * L.z};
  for (const auto& name : kAllDetectors) {
    auto det = detector(name);
    std::vector<Pair> got;
    det->find_pairs(s.box, s.position, s.radius, 0.0, got);
    EXPECT_EQ(normalized(got), want) << name;
  }
}

/// Reusing one detector object for different packings (sizes, boxes, level counts) must not
/// leak state from the previous call.
TEST(Detectors, ReuseAcrossPackings) {
  for (const auto& name : kAllDetectors) {
    auto det = detector(name);
    for (int k = 0; k < 6; ++k) {
      PackingSpec spec;
      spec.n_a = 40 + 30 * k;
      spec.n_b = (k % 3) * 300;
      spec.size_ratio = k % 2 ? 0.13 : 0.5;
      spec.polydisperse = k >= 3;
      spec.nu = 0.5;
      spec.aspect = {1.0, 1.0 + 0.2 * k, 1.0};
      spec.seed = 900 + k;
      const Snapshot s = random_packing(spec);
      std::vector<Pair> got;
      det->find_pairs(s.box, s.position, s.radius, 0.1 * kRadiusA, got);
      EXPECT_EQ(normalized(got), reference_pairs(s.box, s.position, s.radius, 0.1 * kRadiusA)) << name << " k=" << k;
    }
  }
}

}  // namespace
