// Extremes of issue 4: a mixture at r_B/r_A = 0.05 compressed to nu = 0.90, and the time step
// near the stability limit of velocity Verlet (stable at t_c/10, InstabilityError at 1.5 t_c;
// the measured limit against 2 / w_max of the packing).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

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

namespace {
/// Largest angular frequency of the linearised packing: the largest eigenvalue of
/// M^-1/2 H M^-1/2, H the Hessian of the Hookean contact energy (k n n^T along each contact
/// and the geometric term -(k delta / l)(1 - n n^T) across it), by power iteration.
double omega_max(const System& sys) {
  const auto& P = sys.particles;
  const std::size_t n = P.size();
  auto det = make_detector("brute");
  const auto contacts = find_contacts(*det, sys.box, P.position, P.radius);
  struct Block { std::size_t i, j; double kk[3][3]; };
  std::vector<Block> blocks;
  const double k = sys.material.stiffness;
  for (const auto& c : contacts) {
    const Vec3 d = sys.box.minimum_image(P.position[c.i] - P.position[c.j]);
    const double l = norm(d);
    const Vec3 u = d / l;
    const double g = k * c.overlap / l;
    Block b{c.i, c.j, {}};
    for (int a = 0; a < 3; ++a)
      for (int e = 0; e < 3; ++e) b.kk[a][e] = (k + g) * u[a] * u[e] - (a == e ? g : 0.0);
    blocks.push_back(b);
  }
  std::vector<Vec3> x(n), y(n);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g01;
  for (auto& v : x) v = {g01(rng), g01(rng), g01(rng)};
  double lambda = 0;
  for (int it = 0; it < 20000; ++it) {
    double nx = 0;
    for (const auto& v : x) nx += norm2(v);
    nx = std::sqrt(nx);
    for (auto& v : x) v = v / nx;
    std::fill(y.begin(), y.end(), Vec3{0, 0, 0});
    for (const auto& b : blocks) {
      const double si = std::sqrt(P.inv_mass[b.i]), sj = std::sqrt(P.inv_mass[b.j]);
      const Vec3 r = si * x[b.i] - sj * x[b.j];  // relative displacement in mass-weighted units
      Vec3 f{0, 0, 0};
      for (int a = 0; a < 3; ++a) f[a] = b.kk[a][0] * r.x + b.kk[a][1] * r.y + b.kk[a][2] * r.z;
      y[b.i] += si * f;
      y[b.j] -= sj * f;
    }
    double ly = 0;
    for (std::size_t i = 0; i < n; ++i) ly += dot(x[i], y[i]);
    if (it > 100 && std::abs(ly - lambda) < 1e-13 * ly) { lambda = ly; break; }
    lambda = ly;
    x.swap(y);
  }
  return std::sqrt(lambda);
}
}  // namespace

TEST(Extremes, StabilityLimitOfTheDriver) {
  // Velocity Verlet integrates a harmonic mode of angular frequency w stably iff w dt < 2. The
  // limit of a packing is therefore dt* = 2 / w_max, w_max the fastest mode of the linearised
  // contact network; it lies below (2/pi) t_c = 0.64 t_c, the limit of a lone pair, because a
  // particle with several contacts vibrates faster than one contact alone. The scan runs a
  // FIRE-relaxed packing at nu = 0.80 with the paper's damping (which moves the limit by far
  // less than 5%) for 3000 steps at each dt: beyond dt* round-off grows by |lambda| ~ 1.9 per
  // step at 1.05 dt* and the Driver must throw; below it the run must stay bounded.
  System relaxed = dense_packing(0.80);
  fire_relax(relaxed);
  const double wmax = omega_max(relaxed);
  const double tc = relaxed.min_contact_duration();
  const double limit = 2.0 / (wmax * tc);  // dt* / t_c
  std::printf("relaxed: max overlap / r_min = %.3f; w_max = %.4e 1/s; dt* = 2/w_max = %.4f t_c\n",
              relaxed.stats().max_overlap_ratio, wmax, limit);
  ASSERT_GT(limit, 0.2) << "the packing's fastest mode leaves no room above the protocol's bound dt <= 0.2 t_c";
  ASSERT_LT(limit, 2.0 / std::numbers::pi) << "w_max below the frequency of one contact: the Hessian is wrong";
  const Snapshot start = relaxed.snapshot();
  auto unstable_at = [&](double f) {
    System sys(start);
    const double dt = f * sys.min_contact_duration();
    Driver d(sys, dt, 10 * dt);
    try {
      d.run(3000 * dt, "scan");
    } catch (const InstabilityError& e) {
      EXPECT_LT(e.suggested_dt, dt);
      return true;
    }
    return false;
  };
  for (double f : {0.1, 0.2, 0.3, 0.5 * limit, 0.8 * limit, 0.95 * limit}) {
    const bool bad = unstable_at(f);
    std::printf("dt = %.4f t_c (%.2f dt*): %s\n", f, f / limit, bad ? "InstabilityError" : "stable");
    EXPECT_FALSE(bad) << "unstable at dt = " << f << " t_c, below the analytic limit " << limit << " t_c";
  }
  for (double f : {1.05 * limit, 1.2 * limit, 2.0 / std::numbers::pi, 1.0, 1.5}) {
    const bool bad = unstable_at(f);
    std::printf("dt = %.4f t_c (%.2f dt*): %s\n", f, f / limit, bad ? "InstabilityError" : "stable");
    EXPECT_TRUE(bad) << "no InstabilityError at dt = " << f << " t_c, above the analytic limit " << limit << " t_c";
  }
}
