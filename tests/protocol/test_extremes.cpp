// Extremes of issue 4: a mixture at r_B/r_A = 0.05 compressed to nu = 0.90, and the time step
// near the stability limit of velocity Verlet (stable at t_c/10, InstabilityError at 1.5 t_c).
#include <gtest/gtest.h>

#include <cmath>

#include "granmix/detector.hpp"
#include "granmix/fire.hpp"
#include "granmix/integrator.hpp"
#include "granmix/mixture.hpp"
#include "granmix/protocol.hpp"

using namespace granmix;

TEST(Extremes, RadiusRatio005CompressedToNu090) {
  MixtureConfig m;
  m.n_a = 30;
  m.phi = 0.01;
  m.n_b = 2400;  // r_B/r_A = (0.01 * 30 / 2400)^(1/3) = 0.05
  m.seed = 5;
  System sys(make_random_gas(m, Material{}, 0.3, 0.05));
  double rmin = 1e9, rmax = 0;
  for (double r : sys.snapshot().radius) rmin = std::min(rmin, r), rmax = std::max(rmax, r);
  ASSERT_NEAR(rmin / rmax, 0.05, 1e-12);
  // density scaling of the fines to the mass of A (8000x): one t_c for all pairs, a test that
  // takes seconds; the geometry (what this test is about) is unchanged
  sys.scale_mass(1, 1.0 / (0.05 * 0.05 * 0.05));
  const double tc = sys.material.contact_duration(1.5e-3, 1.5e-3);
  Driver d(sys, sys.default_time_step(), 10 * tc);
  ASSERT_NO_THROW(d.deform_to(0.90, 2e-3 / tc, "compress"));
  EXPECT_NEAR(sys.volume_fraction(), 0.90, 1e-12);
  EXPECT_TRUE(std::isfinite(sys.kinetic_energy()));
  EXPECT_TRUE(std::isfinite(sys.stats().potential));
  EXPECT_GT(sys.stats().potential, 0.0);

  FireOptions fo;
  fo.residual_tol = 1e-6;
  const FireResult fr = fire_relax(sys, fo);
  EXPECT_TRUE(fr.converged) << "residual " << fr.residual << " after " << fr.steps << " steps";
  EXPECT_LT(fr.residual, 1e-6);
  EXPECT_FALSE(fr.unjammed);
  EXPECT_TRUE(std::isfinite(fr.potential));
  EXPECT_GT(fr.potential, 0.0);

  const Snapshot s = sys.snapshot();
  for (const auto& p : s.position) ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
  auto brute = make_detector("brute");
  auto hgrid = make_detector("hgrid");
  const auto cb = find_contacts(*brute, s.box, s.position, s.radius);
  const auto ch = find_contacts(*hgrid, s.box, s.position, s.radius);
  ASSERT_EQ(cb.size(), ch.size());
  ASSERT_GT(cb.size(), 3u * 30u);  // the 30 A particles are jammed (most fines rattle in the pores)
  for (std::size_t c = 0; c < cb.size(); ++c) {
    ASSERT_EQ(cb[c].i, ch[c].i);
    ASSERT_EQ(cb[c].j, ch[c].j);
    ASSERT_NEAR(cb[c].overlap, ch[c].overlap, 1e-12 * s.radius[cb[c].i]);
  }
}

namespace {
// A dense packing (nu = 0.82) of a small mixture, relaxed, then given random-ish velocities by
// a short undamped run after a small compression step.
System dense_packing(double nu = 0.82) {
  MixtureConfig m;
  m.n_a = 60;
  m.n_b = 20;  // r_B/r_A = 0.53
  m.seed = 7;
  System sys(make_random_gas(m, Material{}, 0.3, 0.05));
  const double tc = sys.material.contact_duration(1.5e-3, 1.5e-3);
  Driver d(sys, sys.default_time_step(), 10 * tc);
  d.deform_to(nu, 5e-2 / tc, "compress");
  return sys;
}
}  // namespace

TEST(Extremes, VelocityVerletIsStableAtATenthOfTheContactTime) {
  System sys = dense_packing();
  sys.material.viscosity = 0.0;
  sys.material.background_viscosity = 0.0;
  const double dt = sys.default_time_step(1.0 / 10.0);
  VelocityVerlet vv;
  sys.compute_forces();
  const double e0 = sys.kinetic_energy() + sys.stats().potential;
  ASSERT_GT(e0, 0.0);
  double emax = e0, emin = e0, ovmax = 0.0;
  for (int n = 0; n < 4000; ++n) {
    vv.step(sys, dt);
    const double e = sys.kinetic_energy() + sys.stats().potential;
    ASSERT_TRUE(std::isfinite(e)) << "step " << n;
    emax = std::max(emax, e);
    emin = std::min(emin, e);
    ovmax = std::max(ovmax, sys.stats().max_overlap_ratio);
  }
  // bounded, no drift: velocity Verlet's shadow energy oscillates by O(dt^2)
  EXPECT_LT((emax - emin) / e0, 0.05) << "emin " << emin << " emax " << emax << " e0 " << e0;
  // no particle runs through another. The largest overlap of the whole run is 0.83-0.85 of the
  // smaller radius in this frictionless gas of hard collisions (with and without the near list);
  // the overlap at the last step is one sample of a chaotic trajectory (0.41 and 0.58 for two
  // summation orders) and is not asserted.
  EXPECT_LT(ovmax, 1.0);
}

TEST(Extremes, TimeStepBeyondTheLimitThrowsNamingDtWithALastGoodSnapshot) {
  System sys = dense_packing();
  const double tc = sys.min_contact_duration();
  const double dt = 1.5 * tc;
  Driver d(sys, dt, 2 * dt);
  try {
    d.run(2000 * dt, "dense-run");
    FAIL() << "no instability detected at dt = 1.5 t_c";
  } catch (const InstabilityError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("dt"), std::string::npos) << what;
    EXPECT_GT(e.suggested_dt, 0.0);
    EXPECT_LT(e.suggested_dt, dt);
    ASSERT_EQ(e.last_good.size(), sys.particles.size());
    for (std::size_t i = 0; i < e.last_good.size(); ++i) {
      ASSERT_TRUE(std::isfinite(e.last_good.position[i].x) && std::isfinite(e.last_good.position[i].y) &&
                  std::isfinite(e.last_good.position[i].z));
      ASSERT_TRUE(std::isfinite(e.last_good.velocity[i].x));
    }
  }
}

TEST(Extremes, StabilityLimitOfTheDriver) {
  // dt / min t_c scanned on a FIRE-relaxed packing at nu = 0.80 with the paper's damping,
  // 3000 steps each: round-off grows exponentially once dt exceeds the limit of the fastest
  // mode (docs/accuracy.md). A harmonic pair is stable up to dt = 2/omega = (2/pi) t_c = 0.64 t_c.
  System relaxed = dense_packing(0.80);
  fire_relax(relaxed);
  std::printf("relaxed: max overlap / r_min = %.3f\n", relaxed.stats().max_overlap_ratio);
  const Snapshot start = relaxed.snapshot();
  double largest_stable = 0.0;
  for (double f : {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 1.0, 1.5}) {
    System sys(start);
    const double dt = f * sys.min_contact_duration();
    Driver d(sys, dt, 10 * dt);
    bool stable = true;
    try {
      d.run(3000 * dt, "scan");
    } catch (const InstabilityError& e) {
      stable = false;
      EXPECT_LT(e.suggested_dt, dt);
      if (f <= 0.2) std::printf("  %s\n", e.what());
    }
    std::printf("dt = %.2f t_c: %s\n", f, stable ? "stable" : "InstabilityError");
    if (stable && std::abs(largest_stable - (f - 0.1)) < 1e-9) largest_stable = f;  // contiguous from below
    if (stable && f <= 0.2) continue;
    if (f <= 0.2) ADD_FAILURE() << "unstable at dt = " << f << " t_c";
  }
  EXPECT_GE(largest_stable, 0.2);
  EXPECT_LT(largest_stable, 1.5);
  std::printf("largest stable dt (scan, contiguous) = %.1f t_c\n", largest_stable);
}
