// Coulomb friction with a tangential spring (laws/tangential.hpp) against the analytic results
// of the model for solid spheres (I = 2/5 m r^2): the contact point's tangential velocity
// changes by 7/2 of the centres' (J_t / m_ij), so that
// - gross sliding: J_t = mu J_n, the contact point slows by (7/2) mu (1 + e_n) v_n and the
//   centres' tangential velocity by mu (1 + e_n) v_n, each sphere spins up by
//   (5/2) J_t / (m r);
// - sticking (u_t / v_n < (7/2) mu, no normal dashpot, k_t / k = 2/7): the tangential mode has
//   the normal period, the contact point's tangential velocity is reversed (e_t = 1) and the
//   centres' changes by (4/7) u_t;
// - a spinning sphere sliding on a pinned partner loses spin as dw/dt = -(5/2) mu f_n / (m r).
// Then: total angular momentum (orbital + spin) conserved to rounding in a dense cluster, the
// springs carried across forced list rebuilds and storage re-sorts, and a frictionless
// material unchanged by the friction code. The measured numbers go to docs/data/friction/
// (GRANMIX_FRICTION_CSV names the file) for docs/validation.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <random>

#include "granmix/integrator.hpp"
#include "granmix/system.hpp"
#include "support/packing.hpp"

using namespace granmix;
using namespace granmix::testing;

namespace {

Material friction_material(double mu, double gamma, double gamma_t = 0.0) {
  Material m = paper_material(gamma, 0.0);
  m.friction = mu;
  m.tangential_stiffness = 2.0 / 7.0;
  m.tangential_viscosity = gamma_t;
  return m;
}

double sphere_mass(double r) { return kDensity * sphere_volume(r); }

struct Oblique {
  double vn, vt;            // incoming normal (approach) and tangential relative speed
  double vn_out, vt_out;    // outgoing: normal (separation, > 0) and tangential relative velocity of the centres
  double ut_out;            // outgoing tangential velocity of the contact point
  double wi, wj;            // spins (z) after
  double e_n() const { return vn_out / vn; }
  double dvn() const { return vn + vn_out; }  // (1 + e_n) v_n
};

// Two equal spheres (radius r_A) meet with relative velocity (v_n along the line of centres,
// v_t across it), no spin; stepped at dt = t_c * fraction until apart.
Oblique oblique(double mu, double gamma, double vn, double vt, double fraction = 1.0 / 100) {
  const double r = kRadiusA;
  Snapshot s;
  const double L = 20 * r;
  s.box = Box({L, L, L});
  const Vec3 c{0.4 * L, 0.5 * L, 0.5 * L};
  const double gap = 0.02 * r;
  // offset across so that the line of centres is along x when the spheres meet (after
  // 2 gap / v_n): the tangential velocity is then exactly v_t at the contact
  const double y0 = gap * vt / vn;
  s.position = {c - Vec3{r + gap, y0, 0}, c + Vec3{r + gap, y0, 0}};
  s.radius = {r, r};
  s.species = {0, 0};
  s.velocity = {Vec3{0.5 * vn, 0.5 * vt, 0}, Vec3{-0.5 * vn, -0.5 * vt, 0}};
  s.material = friction_material(mu, gamma);
  System sys(s);
  VelocityVerlet vv;
  const double dt = sys.default_time_step(fraction);
  bool touched = false;
  for (int k = 0; k < 200000; ++k) {
    vv.step(sys, dt);
    const Snapshot now = sys.snapshot();
    const double dist = norm(sys.box.minimum_image(now.position[0] - now.position[1]));
    if (dist < 2 * r) touched = true;
    if (touched && dist > 2 * r + 0.01 * r) break;
  }
  EXPECT_TRUE(touched);
  const Snapshot out = sys.snapshot();
  Oblique o{vn, vt, 0, 0, 0, 0, 0};
  const Vec3 v = out.velocity[0] - out.velocity[1];
  o.vn_out = -v.x;  // i is on the left: separation means v_x(i) - v_x(j) < 0
  o.vt_out = v.y;
  if (!out.angular_velocity.empty()) {  // a frictionless material has none
    o.wi = out.angular_velocity[0].z;
    o.wj = out.angular_velocity[1].z;
  }
  // contact point (n = -x): u = v - (r w_i + r w_j) x n, (w z) x (-x) = -w y
  o.ut_out = v.y + r * (o.wi + o.wj);
  return o;
}

// One row of docs/data/friction/collisions.csv (when GRANMIX_FRICTION_CSV names it): the
// measured and the model's normal restitution e_n, the tangential impulse over the model's
// (sliding: (7/2) mu (1 + e_n) v_n of the contact point; sticking: 2 u_t; spin: the spin lost),
// the tangential restitution e_t = -u_t' / u_t of the contact point and the rebound angle of the
// relative velocity (rad from the normal), measured and the model's.
void record(const std::string& row) {
  const char* path = std::getenv("GRANMIX_FRICTION_CSV");
  if (!path) return;
  const bool fresh = !std::ifstream(path).good();
  std::ofstream f(path, std::ios::app);
  if (fresh) f << "regime,mu,u_t_over_v_n,e_n,e_n_model,impulse_ratio,e_t,e_t_model,rebound_angle,rebound_angle_model\n";
  f << row << "\n";
}

}  // namespace

TEST(Friction, GrossSlidingChangesTheTangentialVelocityByMuTimesTheNormalImpulse) {
  const double mu = 0.1, vn = 0.2;
  const double r = kRadiusA, m = sphere_mass(r);
  const double mij = 0.5 * m;
  const double e_expect = LinearSpringDashpot(kStiffness, kViscosity).restitution(mij);
  for (const double psi : {1.0, 2.0, 4.0}) {  // u_t / v_n > (7/2) mu (1 + e_n): slides throughout
    const double vt = psi * vn;
    const Oblique o = oblique(mu, kViscosity, vn, vt);
    EXPECT_NEAR(o.e_n(), e_expect, 5e-3 * e_expect) << "psi " << psi;
    const double jt = mu * o.dvn();  // J_t / m_ij
    EXPECT_NEAR(vt - o.vt_out, jt, 0.01 * jt) << "psi " << psi;
    EXPECT_NEAR(vt - o.ut_out, 3.5 * jt, 0.01 * 3.5 * jt) << "psi " << psi;
    // each sphere: dw = J_t r / I = (5/2) m_ij jt / (m r), both in the same sense
    const double dw = 2.5 * mij * jt / (m * r);
    EXPECT_NEAR(-o.wi, dw, 0.01 * dw);
    EXPECT_NEAR(-o.wj, dw, 0.01 * dw);
    // rebound angle of the relative velocity from the normal, against the rigid-body model
    const double th = std::atan2(o.vt_out, o.vn_out);
    const double th_expect = std::atan2(vt - mu * (1 + e_expect) * vn, e_expect * vn);
    EXPECT_NEAR(th, th_expect, 2e-3) << "psi " << psi;
    record("sliding," + std::to_string(mu) + "," + std::to_string(psi) + "," + std::to_string(o.e_n()) + "," +
           std::to_string(e_expect) + "," + std::to_string((vt - o.ut_out) / (3.5 * mu * o.dvn())) + "," +
           std::to_string(-o.ut_out / vt) + "," + std::to_string(3.5 * mu * (1 + e_expect) / psi - 1) + "," +
           std::to_string(th) + "," + std::to_string(th_expect));
  }
}

TEST(Friction, StickingContactReversesTheContactPointVelocityWhenKtIsTwoSeventhsOfK) {
  const double mu = 0.5, vn = 0.2;
  for (const double psi : {0.25, 0.5, 1.0}) {  // u_t / v_n < (7/2) mu: sticks throughout
    const double vt = psi * vn;
    const Oblique o = oblique(mu, 0.0, vn, vt);
    EXPECT_NEAR(o.e_n(), 1.0, 1e-3);
    const double e_t = -o.ut_out / vt;
    EXPECT_NEAR(e_t, 1.0, 5e-3) << "psi " << psi;
    EXPECT_NEAR(vt - o.vt_out, 4.0 / 7.0 * vt, 0.005 * vt) << "psi " << psi;
    const double th = std::atan2(o.vt_out, o.vn_out);
    const double th_expect = std::atan2(3.0 / 7.0 * vt, vn);
    EXPECT_NEAR(th, th_expect, 2e-3) << "psi " << psi;
    record("sticking," + std::to_string(mu) + "," + std::to_string(psi) + "," + std::to_string(o.e_n()) + ",1," +
           std::to_string((vt - o.ut_out) / (2 * vt)) + "," + std::to_string(-o.ut_out / vt) + ",1," +
           std::to_string(th) + "," + std::to_string(th_expect));
  }
  // and a frictionless material leaves the tangential velocity alone (but for the line of
  // centres turning by v_t t_c / 2 r during the contact)
  const Oblique o = oblique(0.0, 0.0, vn, 0.5 * vn);
  EXPECT_NEAR(o.vt_out, 0.5 * vn, 1e-4 * vn);
  EXPECT_EQ(o.wi, 0.0);
}

TEST(Friction, SpinningSphereOnAPinnedPartnerLosesSpinAtTheSlidingRate) {
  const double mu = 0.2, vn = 0.2, r = kRadiusA, m = sphere_mass(r);
  const double w0 = 4 * vn / r;  // the contact point slides at 4 v_n: > (7/2) mu (1 + e) v_n
  Snapshot s;
  const double L = 20 * r;
  s.box = Box({L, L, L});
  const Vec3 c{0.4 * L, 0.5 * L, 0.5 * L};
  s.position = {c - Vec3{r + 0.02 * r, 0, 0}, c + Vec3{r, 0, 0}};
  s.radius = {r, r};
  s.species = {0, 0};
  s.velocity = {Vec3{vn, 0, 0}, Vec3{}};
  s.angular_velocity = {Vec3{0, 0, w0}, Vec3{}};
  s.material = friction_material(mu, kViscosity);
  System sys(s);
  sys.particles.inv_mass[1] = 0.0;  // pinned (storage is still in input order here)
  VelocityVerlet vv;
  const double dt = sys.default_time_step(1.0 / 100);
  bool touched = false;
  double worst = 0.0;
  for (int k = 0; k < 100000; ++k) {
    vv.step(sys, dt);
    const Snapshot now = sys.snapshot();
    const double dist = norm(now.position[0] - now.position[1]);
    if (dist < 2 * r) touched = true;
    // every step: the spin lost so far is (5/2) mu times the normal velocity lost so far / r
    // (the tangential impulse is mu times the normal one while the contact slides)
    const double dvn = vn - now.velocity[0].x;
    const double dw = w0 - now.angular_velocity[0].z;
    worst = std::max(worst, std::fabs(dw - 2.5 * mu * dvn / r));
    if (touched && dist > 2 * r + 0.01 * r) break;
  }
  ASSERT_TRUE(touched);
  const Snapshot out = sys.snapshot();
  const double e = LinearSpringDashpot(kStiffness, kViscosity).restitution(m);
  const double dw_total = w0 - out.angular_velocity[0].z;
  const double expect = 2.5 * mu * (1 + e) * vn / r;
  EXPECT_NEAR(dw_total, expect, 0.01 * expect);
  EXPECT_LT(worst, 0.01 * expect);
  // the sphere is pushed sideways by the friction: v_y = mu (1 + e) v_n (contact point moving +y)
  EXPECT_NEAR(out.velocity[0].y, -mu * (1 + e) * vn, 0.01 * mu * (1 + e) * vn);
  EXPECT_EQ(out.angular_velocity[1].z, 0.0);  // the pinned partner does not turn
  record("spin," + std::to_string(mu) + "," + std::to_string(r * w0 / vn) + "," + std::to_string(-out.velocity[0].x / vn) +
         "," + std::to_string(e) + "," + std::to_string(dw_total / expect) + ",,,,");
}

namespace {

// A dense cluster of spheres (two sizes) well inside a large box (no periodic image touches),
// converging on its centre with random velocities and spins.
Snapshot cluster(double mu, double gamma, double gamma_t, std::uint64_t seed) {
  PackingSpec spec;
  spec.n_a = 30;
  spec.n_b = 30;
  spec.size_ratio = 0.6;
  spec.nu = 0.35;
  spec.seed = seed;
  Snapshot g = random_gas(spec);
  const Vec3 L0 = g.box.lengths();
  Snapshot s = g;
  s.box = Box(4.0 * L0);
  std::mt19937_64 rng(seed + 5);
  std::uniform_real_distribution<double> u(-1, 1);
  s.velocity.resize(s.size());
  s.angular_velocity.resize(s.size());
  const Vec3 mid = 0.5 * L0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    // unwrap into one compact cluster (the gas was periodic), then move it to the centre
    Vec3 p = g.position[i];
    s.position[i] = p + 1.5 * L0;
    const Vec3 toward = mid - p;
    // tens of m/s: the collisions come within a few thousand steps, with overlaps below 1% of
    // the radius (the linear law's collision does not depend on the speed)
    s.velocity[i] = 40.0 * toward / norm(L0) + 20.0 * Vec3{u(rng), u(rng), u(rng)};
    s.angular_velocity[i] = (20.0 / kRadiusA) * Vec3{u(rng), u(rng), u(rng)};
  }
  s.material = friction_material(mu, gamma, gamma_t);
  return s;
}

Vec3 angular_momentum(const System& sys) {
  const Particles& p = sys.particles;
  Vec3 l{};
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double m = 1.0 / p.inv_mass[i];
    l += m * cross(p.position[i], p.velocity[i]) + (1.0 / p.inv_inertia(i)) * p.omega[i];
  }
  return l;
}

double momentum_scale(const System& sys) {
  const Particles& p = sys.particles;
  double sc = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    sc += norm(cross(p.position[i], p.velocity[i])) / p.inv_mass[i] + norm(p.omega[i]) / p.inv_inertia(i);
  return sc;
}

}  // namespace

TEST(Friction, TotalAngularMomentumIsConservedInADenseClusterWithoutBackgroundDamping) {
  System sys(cluster(0.3, kViscosity, 0.2, 3));
  VelocityVerlet vv;
  const double dt = sys.default_time_step(1.0 / 50);
  const Vec3 l0 = angular_momentum(sys);
  const double sc = momentum_scale(sys);
  double spin0 = 0;
  for (std::size_t i = 0; i < sys.particles.size(); ++i) spin0 += norm(sys.particles.omega[i]);
  std::size_t contacts = 0, sliding = 0;
  double worst = 0;
  for (int k = 0; k < 20000; ++k) {
    if (k % 10 == 0) sys.request_stats();
    vv.step(sys, dt);
    if (k % 10 == 0) {
      contacts += sys.stats().contacts;
      sliding += sys.stats().sliding;
    }
    worst = std::max(worst, norm(angular_momentum(sys) - l0));
  }
  EXPECT_GT(contacts, 500u);
  EXPECT_GT(sliding, 20u);
  EXPECT_LT(sliding, contacts);  // both regimes occur
  EXPECT_LT(worst, 1e-12 * sc) << "scale " << sc;
  double spin1 = 0;
  for (std::size_t i = 0; i < sys.particles.size(); ++i) spin1 += norm(sys.particles.omega[i]);
  EXPECT_GT(std::fabs(spin1 - spin0), 0.05 * spin0);  // the contacts did exchange spin
}

namespace {

// m/s: fast, so that many collisions (each lasting t_c whatever the speed, overlaps of a few
// per cent of r_B) overlap the forced rebuilds and re-sorts, few enough that round-off does not
// grow past the tolerance in the steps of the test
constexpr double kGasSpeed = 300.0;

// A dense periodic gas of frictional spheres, stepped `steps` times; `hook(sys, k)` runs before
// step k. Returns the final state in input order.
template <class Hook>
Snapshot run_gas(int steps, Hook hook) {
  PackingSpec spec;
  spec.n_a = 80;
  spec.n_b = 80;
  spec.size_ratio = 0.5;
  spec.nu = 0.40;
  spec.seed = 11;
  Snapshot s = random_gas(spec);
  random_velocities(s, kGasSpeed, 12);  // fast: collisions within the steps of the test
  s.material = friction_material(0.3, kViscosity, 0.1);
  System sys(s);
  VelocityVerlet vv;
  const double dt = sys.default_time_step(1.0 / 50);
  for (int k = 0; k < steps; ++k) {
    hook(sys, k);
    vv.step(sys, dt);
  }
  return sys.snapshot();
}

double max_difference(const Snapshot& a, const Snapshot& b) {
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    d = std::max(d, norm(a.box.minimum_image(a.position[i] - b.position[i])) / kRadiusA);
    d = std::max(d, norm(a.velocity[i] - b.velocity[i]) / kGasSpeed);
    d = std::max(d, norm(a.angular_velocity[i] - b.angular_velocity[i]) * kRadiusA / kGasSpeed);
  }
  return d;
}

}  // namespace

TEST(Friction, SpringsSurviveForcedListRebuildsAndStorageResorts) {
  const int steps = 1000;
  std::size_t carried = 0;  // springs alive at the forced re-sorts
  const Snapshot base = run_gas(steps, [](System&, int) {});
  const Snapshot rebuilt = run_gas(steps, [](System& sys, int k) {
    if (k % 37 == 5) sys.neighbor_list().invalidate();
  });
  const Snapshot resorted = run_gas(steps, [&carried](System& sys, int k) {
    if (k % 101 == 7) {
      carried += sys.contact_history().active();
      // reverse the storage order, then let the list rebuild (as maintain() does)
      std::vector<std::uint32_t> perm(sys.particles.size());
      for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = std::uint32_t(perm.size() - 1 - i);
      sys.particles.permute(perm);
      sys.neighbor_list().invalidate();
    }
  });
  EXPECT_GT(carried, 50u);
  EXPECT_LT(max_difference(base, rebuilt), 1e-9);
  EXPECT_LT(max_difference(base, resorted), 1e-9);
  // the control: springs dropped at the same rebuilds change the trajectory well beyond that
  const Snapshot dropped = run_gas(steps, [](System& sys, int k) {
    if (k % 101 == 7) {
      sys.neighbor_list().invalidate();
      sys.contact_history().set_records({});
    }
  });
  EXPECT_GT(max_difference(base, dropped), 1e-6);
}

TEST(Friction, FrictionlessMaterialHasNoRotationAndTheSameTrajectory) {
  // the frictionless engine: no rotation arrays, and the tangential keys have no effect at mu = 0
  PackingSpec spec;
  spec.n_a = 80;
  spec.n_b = 80;
  spec.size_ratio = 0.5;
  spec.nu = 0.40;
  Snapshot s = random_gas(spec);
  random_velocities(s, 0.2, 12);
  s.material = paper_material();
  Snapshot t = s;
  t.material.tangential_stiffness = 1.0;
  t.material.tangential_viscosity = 3.0;
  System a(s), b(t);
  EXPECT_FALSE(a.frictional());
  EXPECT_TRUE(a.particles.omega.empty());
  VelocityVerlet va, vb;
  const double dt = a.default_time_step();
  EXPECT_EQ(dt, b.default_time_step());
  for (int k = 0; k < 500; ++k) {
    va.step(a, dt);
    vb.step(b, dt);
  }
  const Snapshot sa = a.snapshot(), sb = b.snapshot();
  for (std::size_t i = 0; i < sa.size(); ++i) {
    EXPECT_EQ(sa.position[i].x, sb.position[i].x);
    EXPECT_EQ(sa.position[i].y, sb.position[i].y);
    EXPECT_EQ(sa.position[i].z, sb.position[i].z);
    EXPECT_EQ(sa.velocity[i].x, sb.velocity[i].x);
    EXPECT_EQ(sa.velocity[i].y, sb.velocity[i].y);
    EXPECT_EQ(sa.velocity[i].z, sb.velocity[i].z);
  }
  EXPECT_TRUE(sa.angular_velocity.empty());
  EXPECT_TRUE(sa.contacts.empty());
}

TEST(Friction, TimeStepCoversTheTangentialMode) {
  Snapshot s;
  s.box = Box({1, 1, 1});
  s.position = {{0.1, 0.1, 0.1}, {0.5, 0.5, 0.5}};
  s.radius = {kRadiusA, kRadiusA};
  s.species = {0, 0};
  s.material = friction_material(0.1, 0.0);
  const double mij = 0.5 * sphere_mass(kRadiusA);
  const double tn = std::numbers::pi / std::sqrt(kStiffness / mij);
  // k_t / k = 2/7: the tangential period equals the normal one
  EXPECT_NEAR(System(s).min_contact_duration(), tn, 1e-12 * tn);
  // a stiffer tangential spring sets the step: pi sqrt(2 m_ij / (7 k_t))
  s.material.tangential_stiffness = 1.0;
  EXPECT_NEAR(System(s).min_contact_duration(), std::numbers::pi * std::sqrt(2 * mij / (7 * kStiffness)), 1e-12 * tn);
  // friction needs the linear law
  s.material.law = "hertz";
  EXPECT_THROW(System{s}, std::invalid_argument);
}
