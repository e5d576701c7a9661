// Verlet (skin) neighbour list: a superset of all contacts at every step, exact at each build,
// rebuilt only when needed; and every detector after many steps of a deforming box.
#include <gtest/gtest.h>

#include <random>

#include "granmix/integrator.hpp"
#include "granmix/neighbor_list.hpp"
#include "granmix/system.hpp"
#include "support/packing.hpp"

using namespace granmix;
using namespace granmix::testing;

namespace {

Particles particles_of(const Snapshot& s) {
  Particles p;
  p.resize(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    p.position[i] = s.position[i];
    p.radius[i] = s.radius[i];
    p.species[i] = s.species[i];
    p.inv_mass[i] = 1.0;
    p.id[i] = std::int64_t(i);
  }
  return p;
}

Snapshot mixture(int na, int nb, double q, double nu, std::uint64_t seed, Vec3 aspect = {1, 1, 1}) {
  PackingSpec spec;
  spec.n_a = na;
  spec.n_b = nb;
  spec.size_ratio = q;
  spec.nu = nu;
  spec.seed = seed;
  spec.aspect = aspect;
  return random_packing(spec);
}

TEST(NeighborList, ExactAtBuildAndValidUntilHalfSkin) {
  for (const std::string det : {"cells", "hgrid", "hgrid-topdown", "brute"}) {
    SCOPED_TRACE(det);
    const Snapshot s = mixture(120, 900, 0.13, 0.64, 3);
    Particles p = particles_of(s);
    const double rmin = 0.13 * kRadiusA, skin = 0.4 * rmin;
    NeighborList nl(make_detector(det), skin);
    Box box = s.box;
    ASSERT_TRUE(nl.update(box, p));
    EXPECT_EQ(nl.rebuilds(), 1u);
    EXPECT_EQ(normalized(nl.pairs()), reference_pairs(box, p.position, p.radius, skin));
    EXPECT_FALSE(nl.update(box, p)) << "no motion: no rebuild";

    // random displacements just below skin / 2 (the rebuild threshold): no rebuild, and the list
    // still holds every contact
    const std::vector<Vec3> x0 = p.position;
    std::mt19937_64 rng(9);
    std::normal_distribution<double> g(0, 1);
    // (not wrapped: integrators move positions continuously; the list wraps at rebuilds)
    for (auto& x : p.position) {
      Vec3 d{g(rng), g(rng), g(rng)};
      x = x + (0.49 * skin / norm(d)) * d;
    }
    EXPECT_FALSE(nl.update(box, p));
    const PairSet have = normalized(nl.pairs());
    EXPECT_TRUE(missing_from(have, reference_pairs(box, p.position, p.radius, 0.0)).empty());
    // a caller that wraps a position behind the list's back makes it jump by L: the cached
    // pair images would be stale, so that must rebuild
    {
      NeighborList nl2(make_detector(det), skin);
      Particles q = p;
      ASSERT_TRUE(nl2.update(box, q));
      std::size_t k = 0;
      while (k < q.size() && q.position[k].x > 0.5 * box.lengths().x) ++k;
      ASSERT_LT(k, q.size());
      q.position[k].x += box.lengths().x;  // the same point, one image over
      EXPECT_TRUE(nl2.update(box, q));
      EXPECT_EQ(normalized(nl2.pairs()), reference_pairs(box, q.position, q.radius, skin));
    }

    // one particle beyond skin / 2: rebuild, exact again
    p.position[7] = box.wrap(x0[7] + Vec3{0.51 * skin, 0, 0});
    EXPECT_TRUE(nl.update(box, p));
    EXPECT_EQ(nl.rebuilds(), 2u);
    EXPECT_EQ(normalized(nl.pairs()), reference_pairs(box, p.position, p.radius, skin));

    // forced rebuild and invalidate
    EXPECT_TRUE(nl.update(box, p, true));
    nl.invalidate();
    EXPECT_TRUE(nl.update(box, p));
    EXPECT_EQ(nl.rebuilds(), 4u);
  }
}

TEST(NeighborList, AffineCompressionTriggersRebuild) {
  const Snapshot s = mixture(150, 0, 1.0, 0.5, 4);
  Particles p = particles_of(s);
  const double skin = 0.4 * kRadiusA;
  NeighborList nl(make_detector("hgrid"), skin);
  Box box = s.box;
  nl.update(box, p);
  const double max_cut = 2 * kRadiusA + skin;
  // a tiny affine shrink (cut-off shortens by far less than the skin): still valid
  double f = 1.0 - 0.1 * skin / max_cut;
  box.set_lengths(box.lengths() * f);
  for (auto& x : p.position) x = box.wrap(x * f);
  EXPECT_FALSE(nl.update(box, p));
  EXPECT_TRUE(missing_from(normalized(nl.pairs()), reference_pairs(box, p.position, p.radius, 0.0)).empty());
  // a shrink that closes the whole skin: must rebuild
  f = 1.0 - 1.2 * skin / max_cut;
  box.set_lengths(box.lengths() * f);
  for (auto& x : p.position) x = box.wrap(x * f);
  EXPECT_TRUE(nl.update(box, p));
  EXPECT_EQ(normalized(nl.pairs()), reference_pairs(box, p.position, p.radius, skin));
}

// The steppers' reported motion bounds spare the O(N) displacement check; a full check measures
// the largest displacement, which replaces the summed bounds (so a stepper whose bound is loose
// does not force a check every step), and that measured displacement grows with an expanding box.
TEST(NeighborList, MeasuredDisplacementReplacesTheReportedBoundsAndGrowsWithTheBox) {
  const Snapshot s = mixture(150, 0, 1.0, 0.5, 4);
  Particles p = particles_of(s);
  const double skin = 0.4 * kRadiusA;
  NeighborList nl(make_detector("hgrid"), skin);
  Box box = s.box;
  ASSERT_TRUE(nl.update(box, p));
  // loose bounds, nothing moves: the checks measure zero, so the list is never rebuilt
  for (int k = 0; k < 100; ++k) {
    nl.report_motion_bound(0.3 * skin);
    ASSERT_FALSE(nl.update(box, p)) << "update " << k;
  }
  EXPECT_EQ(nl.displacement_checks(), 50u) << "bounds 0.3 + 0.3 skin reach skin/2: every second update";
  // honest bounds: one particle moves 0.2 skin per update; the third move (0.6 skin > skin/2)
  // must rebuild although the first two were skipped by the bounds alone
  const Vec3 x7 = p.position[7];
  for (int k = 1; k <= 3; ++k) {
    p.position[7] = x7 + Vec3{0.2 * skin * k, 0, 0};
    nl.report_motion_bound(0.2 * skin);
    EXPECT_EQ(nl.update(box, p), k == 3) << "move " << k;
  }
  EXPECT_EQ(nl.rebuilds(), 2u);
  EXPECT_EQ(normalized(nl.pairs()), reference_pairs(box, p.position, p.radius, skin));
  // a measured 0.45 skin, then the box expands by 1.2 (affinely, no peculiar motion reported):
  // the displacement is now 0.54 skin > skin/2, which the list must see
  const Vec3 x9 = p.position[9];
  p.position[9] = x9 + Vec3{0, 0.45 * skin, 0};
  nl.report_motion_bound(0.3 * skin);
  ASSERT_FALSE(nl.update(box, p));
  nl.report_motion_bound(0.3 * skin);
  ASSERT_FALSE(nl.update(box, p)) << "checked in full: 0.45 skin is below skin/2";
  box.set_lengths(box.lengths() * 1.2);
  for (auto& x : p.position) x = x * 1.2;
  nl.report_motion_bound(0.0);
  EXPECT_TRUE(nl.update(box, p));
  EXPECT_EQ(normalized(nl.pairs()), reference_pairs(box, p.position, p.radius, skin));
}

TEST(NeighborList, ZeroSkinRebuildsEveryCall) {
  const Snapshot s = mixture(80, 0, 1.0, 0.6, 5);
  Particles p = particles_of(s);
  NeighborList nl(make_detector("cells"), 0.0);
  EXPECT_TRUE(nl.update(s.box, p));
  EXPECT_TRUE(nl.update(s.box, p));
  EXPECT_EQ(normalized(nl.pairs()), reference_pairs(s.box, p.position, p.radius, 0.0));
}

// ---------------------------------------------------------------------------------------------
// Many steps of a compressing box (System + VelocityVerlet): the System's own neighbour list
// holds every contact at every checked step and equals the skin reference at each rebuild;
// afterwards every detector matches brute force on the compressed, moved packing.
struct DeformCase {
  const char* name;
  int na, nb;
  double q;
  Vec3 aspect;
  Vec3 rate_dir;  // strain-rate direction (per axis), scaled to reach the target volume
  std::string detector;
  int steps;
};

void run_deformation(const DeformCase& c) {
  SCOPED_TRACE(c.name);
  PackingSpec spec;
  spec.n_a = c.na;
  spec.n_b = c.nb;
  spec.size_ratio = c.q;
  spec.nu = 0.3;
  spec.aspect = c.aspect;
  spec.seed = 31;
  Snapshot s = random_gas(spec);
  s.material = paper_material();
  SystemOptions opt;
  opt.detector = c.detector;
  opt.sort_every_rebuilds = 3;  // exercise spatial re-sorting often
  System sys(s, opt);
  const double dt = sys.default_time_step();
  // peculiar speeds that move a fine ~ skin/2 in ~10-30 steps: frequent rebuilds
  const double rmin = c.q * kRadiusA;
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-1, 1);
  for (auto& v : sys.particles.velocity) v = (0.003 * rmin / dt) * Vec3{u(rng), u(rng), u(rng)};
  // volume shrinks by nu 0.3 -> 0.6 over the run: sum of rates * T = ln(0.5)
  const double sum = c.rate_dir.x + c.rate_dir.y + c.rate_dir.z;
  const double T = c.steps * dt;
  sys.box.set_strain_rate(c.rate_dir * (std::log(0.5) / (sum * T)));
  VelocityVerlet vv;
  std::size_t last_rebuilds = 0;
  int checked_builds = 0;
  for (int k = 0; k < c.steps; ++k) {
    vv.step(sys, dt);
    auto& nl = sys.neighbor_list();
    const auto& P = sys.particles;
    if (nl.rebuilds() != last_rebuilds) {  // built at these very positions (after step 0's drift)
      last_rebuilds = nl.rebuilds();
      if (k > 0 && checked_builds++ % 4 == 0)
        ASSERT_EQ(normalized(nl.pairs()), reference_pairs(sys.box, P.position, P.radius, nl.skin())) << "step " << k;
      continue;
    }
    if (k % 5 == 0) {
      const PairSet touching = reference_pairs(sys.box, P.position, P.radius, 0.0);
      const PairSet miss = missing_from(normalized(nl.pairs()), touching);
      ASSERT_TRUE(miss.empty()) << "step " << k << ": neighbour list lost contacts " << describe(miss);
      // the near list the force loop runs over holds every contact too
      const PairSet near_miss = missing_from(normalized(nl.near().pairs), touching);
      ASSERT_TRUE(near_miss.empty()) << "step " << k << ": near list lost contacts " << describe(near_miss);
    }
  }
  EXPECT_NEAR(sys.volume_fraction(), 0.6, 1e-6);
  EXPECT_GT(sys.neighbor_list().rebuilds(), 20u) << "the test should exercise many rebuilds";
  EXPECT_TRUE(sys.neighbor_list().near_enabled());
  EXPECT_GT(sys.neighbor_list().near_rebuilds(), sys.neighbor_list().rebuilds()) << "near refreshes between rebuilds";
  EXPECT_GT(sys.stats().contacts, 0u);
  // every detector on the final positions
  const auto& P = sys.particles;
  for (const std::string det : {"brute", "cells", "hgrid", "hgrid-topdown"}) {
    auto d = make_detector(det);
    for (double skin : {0.0, 0.4 * rmin}) {
      std::vector<Pair> got;
      d->find_pairs(sys.box, P.position, P.radius, skin, got);
      EXPECT_EQ(normalized(got), reference_pairs(sys.box, P.position, P.radius, skin)) << det << " skin " << skin;
    }
  }
  // the force loop's contact count equals the true number of contacts
  std::size_t contacts = 0;
  for (auto [i, j] : reference_pairs(sys.box, P.position, P.radius, 0.0)) {
    const double d = norm(sys.box.minimum_image(P.position[i] - P.position[j]));
    contacts += P.radius[i] + P.radius[j] - d > 0;
  }
  sys.compute_forces();
  EXPECT_EQ(sys.stats().contacts, contacts);
}

TEST(NeighborList, SystemUnderIsotropicCompressionMono) {
  run_deformation({"mono hgrid", 150, 0, 1.0, {1, 1, 1}, {1, 1, 1}, "hgrid", 3000});
}
TEST(NeighborList, SystemUnderIsotropicCompressionBidisperse013) {
  run_deformation({"0.13 hgrid", 40, 400, 0.13, {1, 1, 1}, {1, 1, 1}, "hgrid", 3000});
  run_deformation({"0.13 hgrid-topdown", 40, 400, 0.13, {1, 1, 1}, {1, 1, 1}, "hgrid-topdown", 1500});
  run_deformation({"0.13 cells", 40, 400, 0.13, {1, 1, 1}, {1, 1, 1}, "cells", 1500});
}
TEST(NeighborList, SystemUnderAnisotropicDeformationOrthorhombic) {
  // one axis compresses, one extends, one is fixed: a general diagonal strain rate
  run_deformation({"aniso 0.5 hgrid", 60, 200, 0.5, {2.1, 1.4, 1}, {1.0, -0.25, 0.25}, "hgrid", 3000});
}

}  // namespace

// The near list (a quarter of the skin, refreshed from the list without detection): exact at
// each refresh, holds every contact while particles move less than half its skin, refreshes
// (without a rebuild of the list) when one moves further, and is the list itself when disabled.
TEST(NeighborList, NearListExactAtRefreshAndHoldsEveryContact) {
  const Snapshot s = mixture(120, 900, 0.13, 0.64, 4);
  Particles p = particles_of(s);
  const double rmin = 0.13 * kRadiusA, skin = 0.4 * rmin;
  NeighborList nl(make_detector("hgrid"), skin, 0.25);
  const Box box = s.box;
  ASSERT_TRUE(nl.near_enabled());
  EXPECT_DOUBLE_EQ(nl.near_skin(), 0.25 * skin);
  ASSERT_TRUE(nl.update(box, p));
  EXPECT_EQ(nl.near_rebuilds(), 1u);
  EXPECT_EQ(normalized(nl.near().pairs), reference_pairs(box, p.position, p.radius, 0.25 * skin));
  EXPECT_LT(nl.near().pairs.size(), nl.pairs().size());
  // the rows of the near list are those of the list, and its image codes too
  const auto near = nl.near();
  for (const std::uint32_t i : near.rows)
    for (std::uint32_t k = near.offsets[i]; k < near.offsets[i + 1]; ++k) ASSERT_EQ(near.pairs[k].i, i);
  // every particle moves just below half the near skin: no refresh, every contact present
  const std::vector<Vec3> x0 = p.position;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0, 1);
  for (auto& x : p.position) {
    Vec3 d{g(rng), g(rng), g(rng)};
    x = x + (0.49 * 0.25 * skin / norm(d)) * d;
  }
  EXPECT_FALSE(nl.update(box, p));
  EXPECT_EQ(nl.near_rebuilds(), 1u);
  EXPECT_TRUE(missing_from(normalized(nl.near().pairs), reference_pairs(box, p.position, p.radius, 0.0)).empty());
  // one particle beyond half the near skin (but within half the skin): a refresh, no rebuild,
  // and the refreshed near list is exact at the new positions
  p.position[11] = x0[11] + Vec3{0.3 * skin, 0, 0};
  EXPECT_FALSE(nl.update(box, p));
  EXPECT_EQ(nl.rebuilds(), 1u);
  EXPECT_EQ(nl.near_rebuilds(), 2u);
  EXPECT_EQ(normalized(nl.near().pairs), reference_pairs(box, p.position, p.radius, 0.25 * skin));
  // disabled: the near list is the list
  NeighborList off(make_detector("hgrid"), skin, 0.0);
  ASSERT_TRUE(off.update(box, p));
  EXPECT_FALSE(off.near_enabled());
  EXPECT_EQ(&off.near().pairs, &off.pairs());
}
