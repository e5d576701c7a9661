// Loading paths and pressure control (include/granmix/loading.hpp) on an fcc lattice, whose
// stress and stiffness with nearest-neighbour springs are known in closed form: the elastic
// stress of 6N contacts of force f = k delta at distance l is sigma = 2 N f l / V on the
// diagonal (sum over the 12 neighbour directions of n_a n_b is 4 delta_ab), zero off it; an
// affine strain leaves every particle balanced (each is a centre of inversion), so the loaded
// lattice stays affine and its stress is that of the affinely strained lattice; for small
// prestress the increments follow C11 = 2k/c, C12 = C44 = k/c (c the cubic cell edge).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "granmix/fire.hpp"
#include "granmix/loading.hpp"
#include "granmix/protocol.hpp"

using namespace granmix;

namespace {

constexpr double kR = 1.5e-3;

// 4 m^3 spheres of radius r at nearest-neighbour distance l = 2r - delta (cell c = l sqrt 2),
// paper material (k = 5e8 N/m), each particle jiggled by `jiggle` x delta when > 0.
Snapshot fcc(int m, double delta, double jiggle = 0.0, std::uint64_t seed = 1) {
  Snapshot s;
  const double l = 2 * kR - delta, c = l * std::numbers::sqrt2;
  s.box = Box({m * c, m * c, m * c});
  const double basis[4][3] = {{0, 0, 0}, {0, 0.5, 0.5}, {0.5, 0, 0.5}, {0.5, 0.5, 0}};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k)
        for (const auto& b : basis) {
          Vec3 x{(i + b[0] + 0.25) * c, (j + b[1] + 0.25) * c, (k + b[2] + 0.25) * c};
          if (jiggle > 0) x += Vec3{U(rng), U(rng), U(rng)} * (jiggle * delta);
          s.position.push_back(x);
          s.radius.push_back(kR);
          s.species.push_back(0);
        }
  s.velocity.assign(s.position.size(), Vec3{});
  return s;
}

double tc_of(const System& sys) { return sys.material.contact_duration(kR, kR); }

}  // namespace

TEST(Loading, ElasticStressOfTheLatticeIsTheClosedForm) {
  const double delta = 2e-6;
  System sys(fcc(3, delta));
  const Tensor3 s = elastic_stress(sys);
  const double n = sys.particles.size(), l = 2 * kR - delta;
  const double expect = 2 * n * sys.material.stiffness * delta * l / sys.box.volume();
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      EXPECT_NEAR(s[a][b], a == b ? expect : 0.0, 1e-9 * expect) << a << b;
}

TEST(Loading, UniaxialAndPureShearFollowTheLatticeStiffness) {
  const double delta = 2e-7, eps = 2e-5;  // prestress delta / l ~ 7e-5, strain below it
  for (LoadingPath path : {LoadingPath::uniaxial, LoadingPath::pure_shear, LoadingPath::isotropic}) {
    System sys(fcc(3, delta));
    const Tensor3 s0 = elastic_stress(sys);
    const Vec3 L0 = sys.box.lengths();
    const double v0 = sys.box.volume();
    const double tc = tc_of(sys);
    Driver d(sys, sys.default_time_step(), 10 * tc);
    const auto rec = load_along(d, path, 1e-6 / tc, eps, 5 * tc, "load");
    ASSERT_GE(rec.size(), 3u) << loading_path_name(path);
    const StressStrainSample& end = rec.back();
    // the strain lands on the target exactly, along the path's axes only
    const Vec3 e = end.strain;
    if (path == LoadingPath::uniaxial) {
      EXPECT_NEAR(e.z, -eps, 1e-15);
      EXPECT_EQ(e.x, 0.0);
      EXPECT_EQ(e.y, 0.0);
    } else if (path == LoadingPath::pure_shear) {
      EXPECT_NEAR(e.x, eps, 1e-15);
      EXPECT_NEAR(e.y, -eps, 1e-15);
      EXPECT_EQ(e.z, 0.0);
      EXPECT_NEAR(sys.box.volume() / v0, 1.0, 1e-14);  // volume conserved
    } else {
      EXPECT_NEAR(e.x + e.y + e.z, -eps, 1e-15);
    }
    EXPECT_NEAR(sys.box.lengths().x, L0.x * std::exp(e.x), 1e-15 * L0.x);
    // the lattice stays affine: its stress is that of the affinely strained lattice
    Snapshot aff = fcc(3, delta);
    for (auto& x : aff.position) x = {x.x * std::exp(e.x), x.y * std::exp(e.y), x.z * std::exp(e.z)};
    aff.box = Box({L0.x * std::exp(e.x), L0.y * std::exp(e.y), L0.z * std::exp(e.z)});
    System ref(aff);
    const Tensor3 sa = elastic_stress(ref);
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(end.stress[a][a], sa[a][a], 1e-6 * std::abs(sa[a][a])) << loading_path_name(path) << a;
    // increments against C11 = 2k/c, C12 = k/c (compression positive: a compressive strain
    // -eps along z raises sigma_zz by C11 eps)
    const double c = (2 * kR - delta) * std::numbers::sqrt2, k = sys.material.stiffness;
    const double C11 = 2 * k / c, C12 = k / c;
    Vec3 de;  // compressive strain increments
    for (int a = 0; a < 3; ++a) de[a] = -e[a];
    for (int a = 0; a < 3; ++a) {
      double expect = 0.0;
      for (int b = 0; b < 3; ++b) expect += (a == b ? C11 : C12) * de[b];
      const double got = end.stress[a][a] - s0[a][a];
      EXPECT_NEAR(got, expect, 0.02 * C11 * eps) << loading_path_name(path) << a;  // prestress terms ~ delta / l
    }
    EXPECT_NEAR(end.pressure, (end.stress[0][0] + end.stress[1][1] + end.stress[2][2]) / 3, 1e-12 * end.pressure);
    // samples in time order, the first at the start
    EXPECT_EQ(rec.front().time, 0.0);
    for (std::size_t i = 1; i < rec.size(); ++i) EXPECT_GT(rec[i].time, rec[i - 1].time);
  }
}

TEST(Loading, PressureControlReachesTheLatticeTarget) {
  // fcc with a jiggle (so the relaxations have work to do), relaxed by FIRE, driven to twice
  // its pressure; P(l) = 2 N k (2r - l) l / V with V = N c^3 / 4, c = l sqrt 2, solved for l
  const double delta = 5e-6;
  System sys(fcc(3, delta, 0.2, 7));
  const double tc = tc_of(sys);
  Driver d(sys, sys.default_time_step(), 10 * tc);
  auto relax = [](System& s) {
    FireOptions fo;
    fo.residual_tol = 1e-9;
    ASSERT_TRUE(fire_relax(s, fo).converged);
  };
  const double k = sys.material.stiffness;
  auto p_of = [&](double l) {
    const double c = l * std::numbers::sqrt2;
    return 8.0 * k * (2 * kR - l) * l / (c * c * c);
  };
  const double target = 2.0 * p_of(2 * kR - delta);
  PressureControl pc;
  pc.target = target;
  pc.tolerance = 1e-4;
  pc.rate = 1e-4 / tc;
  const PressureResult r = relax_to_pressure(d, pc, relax, "pressure");
  ASSERT_TRUE(r.converged) << r.iterations;
  EXPECT_LE(std::abs(r.pressure / target - 1), 1e-4);
  EXPECT_LE(r.iterations, 8);
  EXPECT_EQ(r.history.size(), std::size_t(r.iterations) + 1);
  // the analytic lattice at the target: bisection on l
  double lo = 2 * kR - 4 * delta, hi = 2 * kR - delta;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (p_of(mid) > target ? lo : hi) = mid;
  }
  const double c = 0.5 * (lo + hi) * std::numbers::sqrt2;
  const double nu_expect = 4 * (4.0 / 3.0) * std::numbers::pi * kR * kR * kR / (c * c * c);
  // dP/dnu ~ P/(nu delta/l): a relative 1e-4 in P is ~1e-4 * delta/l in nu
  EXPECT_NEAR(r.nu, nu_expect, 1e-7);
  EXPECT_NEAR(sys.volume_fraction(), r.nu, 1e-15);
}

TEST(Loading, BadInputIsRefusedByName) {
  EXPECT_EQ(parse_loading_path("pure-shear"), LoadingPath::pure_shear);
  try {
    parse_loading_path("shear");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"shear\""), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("uniaxial"), std::string::npos);
  }
  System sys(fcc(2, 1e-6));
  const double tc = tc_of(sys);
  Driver d(sys, sys.default_time_step(), 10 * tc);
  EXPECT_THROW(load_along(d, LoadingPath::uniaxial, 0.0, 1e-3, tc, "x"), std::invalid_argument);
  EXPECT_THROW(load_along(d, LoadingPath::uniaxial, 1e-4 / tc, -1e-3, tc, "x"), std::invalid_argument);
  EXPECT_THROW(load_along(d, LoadingPath::uniaxial, 1e-4 / tc, 1e-3, 0.0, "x"), std::invalid_argument);
  PressureControl pc;
  pc.rate = 1e-4 / tc;
  EXPECT_THROW(relax_to_pressure(d, pc, [](System&) {}, "x"), std::invalid_argument);  // target 0
  pc.target = 1e6;
  pc.rate = 0.0;
  EXPECT_THROW(relax_to_pressure(d, pc, [](System&) {}, "x"), std::invalid_argument);
}
