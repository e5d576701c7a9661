// The Hertz law with Tsuji's dashpot (laws/hertz.hpp): the scaled collision equation against
// the closed-form undamped Hertz collision and Tsuji's own fit of alpha(e); two-particle
// collisions through the engine (System + velocity Verlet) at several impact speeds and size
// ratios against the analytic duration and the prescribed, speed-independent restitution; energy
// conservation of a many-contact packing without damping, its error falling as dt^2.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "granmix/contact_law.hpp"
#include "granmix/integrator.hpp"
#include "granmix/system.hpp"
#include "support/packing.hpp"

using namespace granmix;
using namespace granmix::testing;

namespace {

// int_0^1 (1 - x^{5/2})^{-1/2} dx = sqrt(pi) Gamma(7/5) / Gamma(9/10): an undamped Hertz
// collision lasts 2 I delta_max / v_0 with delta_max = (5 m_eff v_0^2 / 4 K)^{2/5}.
const double kI = std::sqrt(std::numbers::pi) * std::tgamma(1.4) / std::tgamma(0.9);

Material hertz_material(double e, double gamma_b = 0.0) {
  Material m = paper_material(0.0, gamma_b);
  m.law = "hertz";
  m.hertz_restitution = e;
  return m;
}

struct Measured {
  double tc, e, steps;
};

/// Head-on collision of spheres ri, rj at relative speed v0 along an oblique axis, through the
/// engine; duration interpolated between steps, restitution from the velocities after it.
Measured collide(double ri, double rj, double v0, const Material& mat, double fraction = 1.0 / 50) {
  Snapshot s;
  const double L = 12 * std::max(ri, rj);
  s.box = Box({L, L, L});
  const Vec3 axis = Vec3{1, 0.4, -0.3} / norm(Vec3{1, 0.4, -0.3});
  const Vec3 c = Vec3{0.31, 0.47, 0.52} * L;
  const double gap0 = 1e-3 * std::min(ri, rj);
  s.position = {c - (ri + 0.5 * gap0) * axis, c + (rj + 0.5 * gap0) * axis};
  s.radius = {ri, rj};
  s.species = {0, ri == rj ? 0 : 1};
  const double mi = sphere_volume(ri), mj = sphere_volume(rj);
  s.velocity = {(v0 * mj / (mi + mj)) * axis, (-v0 * mi / (mi + mj)) * axis};
  s.material = mat;
  System sys(s);
  const double dt = sys.default_time_step(fraction);
  VelocityVerlet vv;
  auto rel = [&](double& overlap, double& vn) {
    const auto& P = sys.particles;
    const std::size_t a = P.id[0] == 0 ? 0 : 1, b = 1 - a;
    overlap = P.radius[a] + P.radius[b] - norm(sys.box.minimum_image(P.position[a] - P.position[b]));
    vn = dot(P.velocity[a] - P.velocity[b], axis);
  };
  double prev, vn;
  rel(prev, vn);
  double t_start = -1, t_end = -1;
  long n = 1;
  for (; n < 10000000; ++n) {
    vv.step(sys, dt);
    double cur;
    rel(cur, vn);
    const double t = double(n) * dt;
    if (t_start < 0 && cur > 0) t_start = t - dt + dt * (-prev) / (cur - prev);
    if (t_start >= 0 && cur <= 0) {
      t_end = t - dt + dt * prev / (prev - cur);
      break;
    }
    prev = cur;
  }
  EXPECT_GT(t_end, t_start);
  const double steps = (t_end - t_start) / dt;
  for (int k = 0; k < 3; ++k) vv.step(sys, dt);
  rel(prev, vn);
  return {t_end - t_start, -vn / v0, steps};
}

}  // namespace

TEST(Hertz, ScaledCollisionMatchesTheClosedFormUndampedOne) {
  const HertzCollision c = hertz_collision(0.0);
  const double x_max = std::pow(1.25, 0.4);  // delta_max / delta_0 = (5/4)^{2/5}
  EXPECT_NEAR(c.tau_c / (2 * kI * x_max) - 1, 0, 1e-5);
  EXPECT_NEAR(c.x_max / x_max - 1, 0, 1e-5);
  EXPECT_NEAR(c.e, 1.0, 1e-6);
}

TEST(Hertz, AlphaOfRestitutionAgreesWithTsujisFit) {
  // Tsuji et al. (1992) fit alpha(e) for eta = alpha sqrt(m K) with the particle mass m of two
  // equal spheres, m = 2 m_eff: alpha_Tsuji = alpha / sqrt 2. The fit is good to ~0.3% below
  // e = 0.9 (it was made for e in 0.2-0.9).
  for (double e : {0.3, 0.5, 0.7, 0.9}) {
    const double fit = 1.2728 - 4.2783 * e + 11.087 * e * e - 22.348 * std::pow(e, 3) + 27.467 * std::pow(e, 4) -
                       18.022 * std::pow(e, 5) + 4.8218 * std::pow(e, 6);
    const double a = hertz_alpha(e);
    EXPECT_NEAR(a / std::numbers::sqrt2 / fit - 1, 0, 5e-3) << "e = " << e;
    EXPECT_NEAR(hertz_collision(a).e / e - 1, 0, 1e-6) << "e = " << e;
  }
  EXPECT_EQ(hertz_alpha(1.0), 0.0);
  EXPECT_THROW(hertz_alpha(0.0), std::invalid_argument);
  EXPECT_THROW(hertz_alpha(1.5), std::invalid_argument);
}

TEST(Hertz, CollisionDurationAndRestitutionWithinHalfPercentAtEverySpeed) {
  // AA, AB and BB at r_B / r_A = 0.3; v0 over two decades. Undamped: the closed-form duration;
  // damped: the prescribed e at every speed (Tsuji's dashpot), and the duration of the scaled
  // equation, t_c = tau_c(alpha) delta_0 / v_0 with delta_0 = (m_eff v_0^2 / K)^{2/5}.
  const double rA = kRadiusA, rB = 0.3 * kRadiusA;
  const std::pair<double, double> pairs[] = {{rA, rA}, {rA, rB}, {rB, rB}};
  double worst_tc = 0, worst_e = 0, min_steps = 1e300;
  for (double e : {1.0, 0.9, 0.5}) {
    const Material mat = hertz_material(e);
    const HertzCollision scaled = hertz_collision(hertz_alpha(e));
    for (const auto& [ri, rj] : pairs)
      for (double v0 : {0.02, 0.2, 2.0}) {
        const double mi = mat.mass(ri), mj = mat.mass(rj), meff = mi * mj / (mi + mj);
        const double K = mat.hertz_stiffness * std::sqrt(ri * rj / (ri + rj));
        const double d0 = std::pow(meff * v0 * v0 / K, 0.4);
        const double tc = e == 1.0 ? 2 * kI * std::pow(1.25, 0.4) * d0 / v0 : scaled.tau_c * d0 / v0;
        ASSERT_LT(scaled.x_max * d0, mat.hertz_max_overlap * std::min(ri, rj)) << "collision beyond the law's bound";
        const Measured m = collide(ri, rj, v0, mat);
        EXPECT_NEAR(m.tc / tc - 1, 0, 5e-3) << "e " << e << " r " << ri << "," << rj << " v0 " << v0;
        EXPECT_NEAR(m.e / e - 1, 0, 5e-3) << "e " << e << " r " << ri << "," << rj << " v0 " << v0;
        worst_tc = std::max(worst_tc, std::abs(m.tc / tc - 1));
        worst_e = std::max(worst_e, std::abs(m.e / e - 1));
        min_steps = std::min(min_steps, m.steps);
      }
  }
  std::printf("  27 collisions: worst |t_c/t_c,analytic - 1| = %.2e, worst |e/e_set - 1| = %.2e, >= %.0f steps each\n",
              worst_tc, worst_e, min_steps);
}

TEST(Hertz, TimeStepComesFromTheStiffestReachableContact) {
  // dt / fraction = pi sqrt(m_ij / k_t) with k_t = (3/2) K sqrt(delta_max), delta_max =
  // hertz_max_overlap x the smaller radius: the BB pair of a mixture sets it
  Snapshot s = simple_cubic_lattice(2, 0.99);
  s.radius[1] = 0.3 * kRadiusA;
  s.species[1] = 1;
  s.material = hertz_material(0.9);
  System sys(s);
  const double rB = 0.3 * kRadiusA, mB = s.material.mass(rB);
  const double k_t = 1.5 * s.material.hertz_stiffness * std::sqrt(0.5 * rB) * std::sqrt(s.material.hertz_max_overlap * rB);
  EXPECT_NEAR(sys.min_contact_duration() / (std::numbers::pi * std::sqrt(0.5 * mB / k_t)) - 1, 0, 1e-12);
  EXPECT_NEAR(s.material.contact_duration(rB, rB) / sys.min_contact_duration() - 1, 0, 1e-12);
}

TEST(Hertz, EnergyOfAPackingWithoutDampingErrorFallsAsDtSquared) {
  // 64 spheres on a squeezed simple cubic lattice (192 Hertz contacts), random velocities of
  // 1e-2 of the elastic energy: velocity Verlet's energy error oscillates with an amplitude
  // proportional to dt^2 and does not drift.
  Snapshot s = simple_cubic_lattice(4, 0.995);
  s.material = hertz_material(1.0);
  s.material.hertz_max_overlap = 0.02;
  {
    System probe(s);
    probe.request_stats();
    probe.compute_forces();
    const double U0 = probe.stats().potential;
    std::mt19937_64 rng(3);
    std::normal_distribution<double> N(0, 1);
    s.velocity.assign(s.size(), {});
    double ke = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      s.velocity[i] = {N(rng), N(rng), N(rng)};
      ke += 0.5 * s.material.mass(s.radius[i]) * norm2(s.velocity[i]);
    }
    for (auto& v : s.velocity) v = std::sqrt(1e-2 * U0 / ke) * v;
  }
  double err[2];
  for (int h = 0; h < 2; ++h) {
    System sys(s);
    const double dt = sys.default_time_step(h == 0 ? 1.0 / 25 : 1.0 / 50);
    const long steps = long(std::llround(400 * sys.min_contact_duration() / dt));
    VelocityVerlet vv;
    sys.request_stats();
    sys.compute_forces();
    const double E0 = sys.kinetic_energy() + sys.stats().potential;
    double dev = 0;
    for (long n = 0; n < steps; ++n) {
      sys.request_stats();
      vv.step(sys, dt);
      dev = std::max(dev, std::abs(sys.kinetic_energy() + sys.stats().potential - E0) / E0);
    }
    err[h] = dev;
  }
  std::printf("  Hertz lattice: max |dE|/E = %.3e at dt = t_c/25, %.3e at t_c/50 (ratio %.2f)\n", err[0], err[1],
              err[0] / err[1]);
  EXPECT_LT(err[1], 1e-4);
  EXPECT_NEAR(err[0] / err[1], 4.0, 1.0);
}

TEST(Hertz, LawIsRegisteredAndItsPartsAgree) {
  EXPECT_EQ(contact_law_names(), (std::vector<std::string>{"linear", "hertz"}));
  Material m;
  m.law = "hookean";
  EXPECT_THROW(m.validate(), std::invalid_argument);
  try {
    (void)make_contact_law(m);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("material.law = \"hookean\""), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("linear, hertz"), std::string::npos) << e.what();
  }
  const HertzTsuji h(hertz_material(0.7));
  // the elastic part and its derivatives, against each other
  const double r = 1e-3, d = 2e-6, eps = 1e-9;
  EXPECT_NEAR(h.stiffness(d, r) / ((h.elastic_force(d + eps, r) - h.elastic_force(d - eps, r)) / (2 * eps)) - 1, 0, 1e-6);
  EXPECT_NEAR(h.elastic_force(d, r) / ((h.potential(d + eps, r) - h.potential(d - eps, r)) / (2 * eps)) - 1, 0, 1e-6);
  EXPECT_EQ(h.elastic_force(-d, r), 0.0);
  EXPECT_EQ(h.elastic_only().alpha, 0.0);
}
