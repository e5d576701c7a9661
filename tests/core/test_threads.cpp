// Threads inside a run: the same steps on 1, 2 and 3 threads give the same positions, velocities
// and forces to the last bit (force_blocks.hpp explains why they can), in every traversal of the
// force loop (rows on a dense packing, flat on a sea of fines; with and without prefetching) and
// under compression (list rebuilds, re-sorting, near-list refreshes on the way).
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "granmix/integrator.hpp"
#include "granmix/system.hpp"
#include "granmix/threads.hpp"
#include "support/states.hpp"

using namespace granmix;

namespace {

struct Result {
  std::vector<Vec3> x, v, f;
  int blocks = 0;
  std::size_t rebuilds = 0, near_rebuilds = 0, checks = 0;
};

// `steps` velocity-Verlet steps at `threads` threads, the box compressing at `rate` per axis
// (1/s), sampling statistics every 7th step as the Driver does on its sampling steps.
Result run(const Snapshot& s, int threads, int steps, double rate, std::size_t prefetch_min) {
  set_thread_count(threads);
  SystemOptions opt;
  opt.prefetch_min_particles = prefetch_min;
  opt.threads_min_particles = 0;  // threads at every size (by default only large systems use them)
  System sys(s, opt);
  sys.box.set_isotropic_strain_rate(rate);
  VelocityVerlet vv;
  const double dt = sys.default_time_step(0.02);
  int blocks = 0;
  for (int k = 0; k < steps; ++k) {
    if (k % 7 == 3) sys.request_stats();
    vv.step(sys, dt);
    blocks = std::max(blocks, sys.force_blocks());
  }
  Result r;
  const Snapshot out = sys.snapshot();  // input order, whatever the storage order
  r.x = out.position;
  r.v = out.velocity;
  r.f.resize(out.size());
  for (std::size_t k = 0; k < sys.particles.size(); ++k) r.f[std::size_t(sys.particles.id[k])] = sys.particles.force[k];
  r.blocks = blocks;
  r.rebuilds = sys.neighbor_list().rebuilds();
  r.near_rebuilds = sys.neighbor_list().near_rebuilds();
  r.checks = sys.neighbor_list().displacement_checks();
  return r;
}

// bitwise: memcmp, so that -0.0 against 0.0 or a NaN would count as a difference too
std::size_t differing(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) n += std::memcmp(&a[i], &b[i], sizeof(Vec3)) != 0;
  return n;
}

Result expect_thread_independent(const Snapshot& s, int steps, double rate, std::size_t prefetch_min) {
  const int saved = thread_count();
  const Result one = run(s, 1, steps, rate, prefetch_min);
  EXPECT_EQ(one.blocks, 1);
  for (int t : {2, 3}) {
    const Result r = run(s, t, steps, rate, prefetch_min);
    EXPECT_EQ(r.blocks, t) << "the threaded loop did not run";
    EXPECT_EQ(r.rebuilds, one.rebuilds);
    EXPECT_EQ(r.near_rebuilds, one.near_rebuilds);
    EXPECT_EQ(differing(r.x, one.x), 0u) << t << " threads: positions differ from 1 thread";
    EXPECT_EQ(differing(r.v, one.v), 0u) << t << " threads: velocities differ from 1 thread";
    EXPECT_EQ(differing(r.f, one.f), 0u) << t << " threads: forces differ from 1 thread";
  }
  set_thread_count(saved);
  return one;
}

Snapshot with_random_velocities(Snapshot s, double vmax, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-vmax, vmax);
  s.velocity.resize(s.size());
  for (auto& v : s.velocity) v = {u(rng), u(rng), u(rng)};
  return s;
}

}  // namespace

TEST(Threads, DensePackingRowTraversalIsBitwiseIndependentOfTheThreadCount) {
  // W1 (1050 equal spheres at nu = 0.82): ~6 pairs per row, the row traversal
  const Snapshot s = with_random_velocities(states::peer_state("packed_w1"), 0.05, 1);
  expect_thread_independent(s, 200, -2.0, std::size_t(1) << 30);
}

TEST(Threads, PrefetchingLoopIsBitwiseIndependentOfTheThreadCount) {
  const Snapshot s = with_random_velocities(states::peer_state("packed_w1"), 0.05, 2);
  expect_thread_independent(s, 120, -2.0, 0);
}

TEST(Threads, SeaOfFinesFlatTraversalUnderCompressionIsBitwiseIndependent) {
  // 100 coarse + 3000 fines (r_B/r_A = 0.2) in a gas at nu = 0.45, compressed fast: few pairs per
  // row (the flat traversal), many list rebuilds and a re-sort on the way
  const Snapshot gas = with_random_velocities(states::random_gas(100, 3000, 0.2 * states::kRadiusA, 0.45, 3), 0.5, 3);
  expect_thread_independent(gas, 400, -40.0, std::size_t(1) << 30);
}

TEST(Threads, LargeSystemWithThreadedListChecksAndNearListIsBitwiseIndependent) {
  // 8 copies of W1 (8400 particles), compressed: the displacement check and the near list's
  // refresh run on the way, and on threads too
  const Snapshot s = with_random_velocities(states::tile(states::peer_state("packed_w1"), 2), 20.0, 4);
  const Result one = expect_thread_independent(s, 1500, -200.0, std::size_t(1) << 30);
  EXPECT_GE(one.near_rebuilds, 3u) << "the near list was not refreshed: the test does not cover it";
  EXPECT_GE(one.checks, 3u) << "no displacement check ran: the test does not cover it";
}

TEST(Threads, SetThreadCountRejectsZero) {
  EXPECT_THROW(set_thread_count(0), std::invalid_argument);
  EXPECT_GE(core_count(), 1);
}
