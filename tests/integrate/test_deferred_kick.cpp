// Velocity Verlet's deferred final kick (Stepper::step_and_continue): the last half kick of a
// step is applied in the next step's pass over the particles. The trajectory must be the one of
// plain steps bit for bit, with damping, a deforming box and re-sorting of storage.
#include <gtest/gtest.h>

#include "granmix/integrator.hpp"
#include "granmix/system.hpp"
#include "support/packing.hpp"

using namespace granmix;
using namespace granmix::testing;

namespace {

System make_system() {
  Snapshot s = random_packing({.n_a = 80, .n_b = 400, .size_ratio = 0.25, .nu = 0.62, .seed = 21});
  s.material = paper_material(1.0, 0.1);
  random_velocities(s, 0.05, 4);
  SystemOptions opt;
  opt.sort_every_rebuilds = 1;  // re-sort at every rebuild: storage moves under a pending kick
  System sys(s, opt);
  sys.box.set_strain_rate({-2.0, -1.0, 0.5});
  return sys;
}

void expect_bitwise_equal(const System& a, const System& b) {
  ASSERT_EQ(a.particles.size(), b.particles.size());
  for (std::size_t k = 0; k < a.particles.size(); ++k) {
    ASSERT_EQ(a.particles.id[k], b.particles.id[k]);
    for (int c = 0; c < 3; ++c) {
      ASSERT_EQ(a.particles.position[k][c], b.particles.position[k][c]) << "particle " << k;
      ASSERT_EQ(a.particles.velocity[k][c], b.particles.velocity[k][c]) << "particle " << k;
      ASSERT_EQ(a.particles.force[k][c], b.particles.force[k][c]) << "particle " << k;
    }
  }
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.box.lengths().x, b.box.lengths().x);
}

}  // namespace

TEST(DeferredKick, StepAndContinueThenSyncIsBitwiseThePlainTrajectory) {
  System plain = make_system(), deferred = make_system();
  VelocityVerlet a, b;
  const double dt = plain.default_time_step();
  for (int n = 0; n < 1500; ++n) {
    a.step(plain, dt);
    if (n % 100 == 99) b.step(deferred, dt);  // a synced step now and then, as on sampling steps
    else b.step_and_continue(deferred, dt);
  }
  b.sync(deferred);
  ASSERT_GT(plain.neighbor_list().rebuilds(), 2u) << "storage was never re-sorted: the test proves less";
  expect_bitwise_equal(plain, deferred);
  // a change of dt between steps: the pending kick uses the dt of its own step
  a.step(plain, dt);
  b.step_and_continue(deferred, dt);
  a.step(plain, 0.5 * dt);
  b.step(deferred, 0.5 * dt);
  expect_bitwise_equal(plain, deferred);
}

TEST(DeferredKick, PendingKickLeavesVelocitiesHalfAStepBehindAndResetRefuses) {
  System plain = make_system(), deferred = make_system();
  VelocityVerlet a, b;
  const double dt = plain.default_time_step();
  a.step(plain, dt);
  b.step_and_continue(deferred, dt);
  // positions and forces are final, velocities are not (v(t+dt/2) instead of v(t+dt))
  double dv = 0.0;
  for (std::size_t k = 0; k < plain.particles.size(); ++k) {
    EXPECT_EQ(plain.particles.position[k].x, deferred.particles.position[k].x);
    dv = std::max(dv, std::abs(plain.particles.velocity[k].x - deferred.particles.velocity[k].x));
  }
  EXPECT_GT(dv, 0.0);
  EXPECT_THROW(b.reset(), std::logic_error);
  b.sync(deferred);
  b.sync(deferred);  // idempotent
  expect_bitwise_equal(plain, deferred);
  EXPECT_NO_THROW(b.reset());
}
