// Two-particle head-on collision with the linear spring-dashpot: contact duration t_c and
// restitution e = exp(-gamma t_c / 2 m_ij) (paper section 2), for A-A, A-B and B-B at
// r_B / r_A = 0.13, within 0.5% at dt = t_c / 50; the error falls as dt^2.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "granmix/integrator.hpp"
#include "granmix/system.hpp"
#include "support/packing.hpp"

using namespace granmix;
using namespace granmix::testing;

namespace {

constexpr double kSizeRatio = 0.13;

struct Analytic {
  double mij, tc, e;
};
/// Independent of Material: m = rho 4/3 pi r^3, m_ij = m_i m_j / (m_i + m_j),
/// t_c = pi / sqrt(k/m_ij - (gamma / 2 m_ij)^2), e = exp(-gamma t_c / 2 m_ij).
Analytic analytic(double ri, double rj, double gamma) {
  const double mi = kDensity * sphere_volume(ri), mj = kDensity * sphere_volume(rj);
  const double mij = mi * mj / (mi + mj);
  const double tc = std::numbers::pi / std::sqrt(kStiffness / mij - std::pow(gamma / (2 * mij), 2));
  return {mij, tc, std::exp(-gamma * tc / (2 * mij))};
}

struct Measured {
  double tc, e;
  double dt;
};

/// Collides two spheres head-on along x (relative speed v0) and measures the contact duration
/// (start and end interpolated linearly between steps) and the restitution coefficient.
/// `fraction` = dt / t_c; the time step comes from System::default_time_step(fraction).
/// `phase` in (0, 1) sets where inside a time step the contact begins (the contact starts at
/// t = (3 + phase) dt): the dashpot force jumps at contact start and end, so the error of a
/// single collision depends on this phase.
Measured collide(double ri, double rj, double fraction, double phase = 0.3, double gamma = kViscosity,
                 Vec3 axis = {1, 0, 0}, Vec3 centre = {0.31, 0.47, 0.52}) {
  const double v0 = 0.2;  // m/s relative speed (irrelevant for the linear law)
  Snapshot s;
  const double L = 12 * std::max(ri, rj);
  s.box = Box({L, L, L});
  axis = axis / norm(axis);
  const Vec3 c = centre * L;  // contact point (fractions of the box); the System wraps positions
  const double gap0 = (3 + phase) * v0 * fraction * analytic(ri, rj, gamma).tc;
  s.position = {c - (ri + 0.5 * gap0) * axis, c + (rj + 0.5 * gap0) * axis};
  s.radius = {ri, rj};
  s.species = {ri == kRadiusA ? 0 : 1, rj == kRadiusA ? 0 : 1};
  // equal and opposite momenta: the centre of mass rests
  const double mi = sphere_volume(ri), mj = sphere_volume(rj);
  s.velocity = {(v0 * mj / (mi + mj)) * axis, (-v0 * mi / (mi + mj)) * axis};
  s.material = paper_material(gamma, 0.0);
  System sys(s);
  const double dt = sys.default_time_step(fraction);
  VelocityVerlet vv;
  auto overlap = [&] {
    const auto& P = sys.particles;
    const std::size_t a = P.id[0] == 0 ? 0 : 1, b = 1 - a;
    return P.radius[a] + P.radius[b] - norm(sys.box.minimum_image(P.position[a] - P.position[b]));
  };
  auto vrel = [&] {
    const auto& P = sys.particles;
    const std::size_t a = P.id[0] == 0 ? 0 : 1, b = 1 - a;
    return dot(P.velocity[a] - P.velocity[b], axis);
  };
  const double v_before = vrel();
  double prev = overlap(), t_start = -1, t_end = -1;
  const double tc_guess = analytic(ri, rj, gamma).tc;
  const int max_steps = int(10 * tc_guess / dt) + 1000;
  for (int n = 1; n <= max_steps; ++n) {
    vv.step(sys, dt);
    const double cur = overlap();
    const double t = n * dt;
    if (t_start < 0 && cur > 0) t_start = t - dt + dt * (-prev) / (cur - prev);
    if (t_start >= 0 && cur <= 0) {
      t_end = t - dt + dt * prev / (prev - cur);
      break;
    }
    prev = cur;
  }
  EXPECT_GT(t_start, 0);
  EXPECT_GT(t_end, t_start);
  for (int n = 0; n < 5; ++n) vv.step(sys, dt);  // well clear of the contact
  EXPECT_LT(overlap(), 0);
  return {t_end - t_start, -vrel() / v_before, dt};
}

struct PairCase {
  const char* name;
  double ri, rj;
};
const PairCase kPairs[] = {{"AA", kRadiusA, kRadiusA},
                           {"AB", kRadiusA, kSizeRatio * kRadiusA},
                           {"BB", kSizeRatio * kRadiusA, kSizeRatio * kRadiusA}};

TEST(Collision, PaperValuesOfTheMaterial) {
  // spec.md: t_c(AA) = 5.28e-7 s, e(AA) = 0.981; t_c(BB) / t_c(AA) ~ (r_B / r_A)^(3/2)
  const Analytic aa = analytic(kRadiusA, kRadiusA, kViscosity);
  EXPECT_NEAR(aa.tc, 5.28e-7, 0.005e-7);
  EXPECT_NEAR(aa.e, 0.981, 0.0005);
  Material m = paper_material();
  EXPECT_NEAR(m.contact_duration(kRadiusA, kRadiusA) / aa.tc, 1.0, 1e-12);
  EXPECT_NEAR(m.restitution(aa.mij) / aa.e, 1.0, 1e-12);
  const Analytic bb = analytic(kSizeRatio * kRadiusA, kSizeRatio * kRadiusA, kViscosity);
  EXPECT_NEAR(bb.tc / aa.tc, std::pow(kSizeRatio, 1.5), 0.02 * std::pow(kSizeRatio, 1.5));
  EXPECT_NEAR(bb.e, 0.671, 0.01);  // LAMMPS peer's figure at 0.1305 (README)
  // overdamped contacts have no t_c
  Material od = paper_material(1e3, 0.0);
  EXPECT_THROW(od.contact_duration(1e-5, 1e-5), std::domain_error);
}

const double kPhases[] = {0.1, 0.3, 0.5, 0.7, 0.9};

TEST(Collision, DurationAndRestitutionWithinHalfPercentAtTcOver50) {
  for (const auto& pc : kPairs) {
    SCOPED_TRACE(pc.name);
    const Analytic a = analytic(pc.ri, pc.rj, kViscosity);
    for (double phase : kPhases) {
      SCOPED_TRACE("contact phase " + std::to_string(phase));
      const Measured m = collide(pc.ri, pc.rj, 1.0 / 50, phase);
      EXPECT_NEAR(m.dt, a.tc / 50, 1e-9 * a.tc) << "default time step = t_c / 50 of the pair present";
      EXPECT_NEAR(m.tc / a.tc, 1.0, 0.005) << "t_c measured " << m.tc << " expected " << a.tc;
      EXPECT_NEAR(m.e / a.e, 1.0, 0.005) << "e measured " << m.e << " expected " << a.e;
    }
  }
}

TEST(Collision, ObliqueAxisAndAcrossThePeriodicBoundary) {
  // the same collision along a diagonal, and with the contact point on box faces and corners
  const Analytic a = analytic(kRadiusA, kSizeRatio * kRadiusA, kViscosity);
  const Measured ref = collide(kRadiusA, kSizeRatio * kRadiusA, 1.0 / 50, 0.5);
  for (const Vec3 centre : {Vec3{0.31, 0.47, 0.52}, Vec3{0.0, 0.5, 0.5}, Vec3{0, 0, 0}, Vec3{1.0, 0.999999, 0.3}}) {
    const Measured m = collide(kRadiusA, kSizeRatio * kRadiusA, 1.0 / 50, 0.5, kViscosity, {1, -2, 0.5}, centre);
    EXPECT_NEAR(m.tc / a.tc, 1.0, 0.005);
    EXPECT_NEAR(m.tc / ref.tc, 1.0, 1e-6) << "the direction and place of a collision do not matter";
    EXPECT_NEAR(m.e / ref.e, 1.0, 1e-6);
  }
}

TEST(Collision, ElasticWithoutDashpot) {
  for (const auto& pc : kPairs) {
    SCOPED_TRACE(pc.name);
    const Analytic a = analytic(pc.ri, pc.rj, 0.0);
    for (double phase : kPhases) {
      const Measured m = collide(pc.ri, pc.rj, 1.0 / 50, phase, 0.0);
      EXPECT_NEAR(m.tc / a.tc, 1.0, 0.005);
      EXPECT_NEAR(m.e, 1.0, 2e-3);
    }
  }
}

/// Signed errors at dt = t_c/25, /50, /100, averaged over 8 contact phases (a packing sees all
/// phases); the least-squares slope of log|mean error| against log(dt) is the order of
/// convergence. Velocity Verlet is second order for the spring; a dashpot that sees the
/// half-step velocity v(t + dt/2) instead of v(t + dt) is first order (effective stiffness and
/// viscosity both scaled by 1 + gamma dt / 2 m_ij).
TEST(Collision, ErrorFallsAsDtSquared) {
  const double fractions[] = {1.0 / 25, 1.0 / 50, 1.0 / 100};
  for (const auto& pc : kPairs) {
    SCOPED_TRACE(pc.name);
    const Analytic a = analytic(pc.ri, pc.rj, kViscosity);
    double etc[3], ee[3];
    for (int k = 0; k < 3; ++k) {
      etc[k] = ee[k] = 0;
      for (int j = 0; j < 8; ++j) {
        const Measured m = collide(pc.ri, pc.rj, fractions[k], (j + 0.5) / 8);
        etc[k] += (m.tc / a.tc - 1) / 8;
        ee[k] += (m.e / a.e - 1) / 8;
      }
    }
    auto order = [&](const double* err) {
      double sx = 0, sy = 0, sxx = 0, sxy = 0;
      for (int k = 0; k < 3; ++k) {
        const double x = std::log(fractions[k]), y = std::log(std::abs(err[k]));
        sx += x; sy += y; sxx += x * x; sxy += x * y;
      }
      return (3 * sxy - sx * sy) / (3 * sxx - sx * sx);
    };
    const double ptc = order(etc), pe = order(ee);
    std::printf("  %s: t_c error %+.3e %+.3e %+.3e (order %.2f); e error %+.3e %+.3e %+.3e (order %.2f)\n", pc.name,
                etc[0], etc[1], etc[2], ptc, ee[0], ee[1], ee[2], pe);
    EXPECT_NEAR(ptc, 2.0, 0.3) << "contact duration";
    EXPECT_NEAR(pe, 2.0, 0.3) << "restitution";
  }
}

}  // namespace
