// Box (periodic, minimum image, wrapping, deformation), Material formulas, contact law,
// particle storage.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "granmix/box.hpp"
#include "granmix/contact_law.hpp"
#include "granmix/material.hpp"
#include "granmix/particles.hpp"
#include "support/packing.hpp"

using namespace granmix;
using namespace granmix::testing;

TEST(Box, RejectsNonPositiveOrNonFiniteEdges) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::nan("");
  for (const Vec3 L : {Vec3{0, 1, 1}, Vec3{1, -1, 1}, Vec3{1, 1, nan}, Vec3{inf, 1, 1}, Vec3{1, 1, -0.0}})
    EXPECT_THROW(Box{L}, std::invalid_argument);
  Box b({1, 2, 3});
  EXPECT_DOUBLE_EQ(b.volume(), 6);
  EXPECT_DOUBLE_EQ(b.min_length(), 1);
  EXPECT_THROW(b.set_lengths({1, 0, 1}), std::invalid_argument);
  EXPECT_EQ(b.lengths().y, 2) << "a refused set_lengths leaves the box unchanged";
}

TEST(Box, MinimumImageIsTheShortestImage) {
  const Box b({1.0, 1.7, 2.3});
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  for (int n = 0; n < 20000; ++n) {
    const Vec3 d{u(rng), u(rng) * 1.7, u(rng) * 2.3};
    const Vec3 m = b.minimum_image(d);
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE(std::abs(m[k]), 0.5 * b.lengths()[k] * (1 + 1e-15));
      const double images = (d[k] - m[k]) / b.lengths()[k];
      EXPECT_NEAR(images, std::round(images), 1e-9) << "differs by a whole number of box edges";
    }
  }
}

TEST(Box, WrappedMinimumImageAgreesForWrappedPositions) {
  const Box b({1.0, 1.7, 2.3});
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0, 1);
  for (int n = 0; n < 20000; ++n) {
    const Vec3 x{u(rng), 1.7 * u(rng), 2.3 * u(rng)}, y{u(rng), 1.7 * u(rng), 2.3 * u(rng)};
    const Vec3 a = b.minimum_image(x - y), w = b.minimum_image_wrapped(x - y);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], w[k], 1e-15);
  }
}

TEST(Box, WrapLandsInHalfOpenBox) {
  const Box b({1.0, 1.7, 2.3});
  const double L = 1.0;
  const double cases[] = {0.0, -0.0, std::nextafter(L, 0.0), L, std::nextafter(L, 2.0), -1e-300, -1e-17, -L,
                          3.5 * L, -2.25 * L, 1e9 + 0.25, -std::numeric_limits<double>::denorm_min()};
  for (double x : cases) {
    const Vec3 w = b.wrap({x, x * 1.7, x * 2.3});
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(w[k], 0.0) << "x = " << x;
      EXPECT_LT(w[k], b.lengths()[k]) << "x = " << x;
    }
  }
  EXPECT_DOUBLE_EQ(b.wrap({3.25, 0, 0}).x, 0.25);
  EXPECT_DOUBLE_EQ(b.wrap({-0.25, 0, 0}).x, 0.75);
  EXPECT_EQ(b.wrap({std::nextafter(L, 0.0), 0, 0}).x, std::nextafter(L, 0.0)) << "values just below L stay";
}

TEST(Box, StrainRateAndAffineVelocity) {
  Box b({1, 2, 3});
  EXPECT_EQ(b.strain_rate().x, 0);
  b.set_isotropic_strain_rate(-0.5);
  EXPECT_EQ(b.strain_rate().z, -0.5);
  b.set_strain_rate({1, -2, 0});
  const Vec3 v = b.affine_velocity({0.5, 0.25, 7});
  EXPECT_DOUBLE_EQ(v.x, 0.5);
  EXPECT_DOUBLE_EQ(v.y, -0.5);
  EXPECT_DOUBLE_EQ(v.z, 0);
}

TEST(Material, PaperFormulas) {
  Material m;  // defaults are the paper's
  EXPECT_EQ(m.density, 2000);
  EXPECT_EQ(m.stiffness, 5e8);
  EXPECT_EQ(m.viscosity, 1);
  EXPECT_EQ(m.background_viscosity, 0.1);
  const double mA = 2000 * 4.0 / 3.0 * std::numbers::pi * std::pow(1.5e-3, 3);
  EXPECT_NEAR(m.mass(1.5e-3) / mA, 1, 1e-14);
  EXPECT_NEAR(Material::reduced_mass(mA, mA), mA / 2, 1e-20);
  EXPECT_NEAR(Material::reduced_mass(2.0, 6.0), 1.5, 1e-15);
  // t_c(AA) = 5.28e-7 s, e(AA) = 0.981 (spec.md)
  EXPECT_NEAR(m.contact_duration(1.5e-3, 1.5e-3), 5.28e-7, 0.005e-7);
  EXPECT_NEAR(m.restitution(mA / 2), 0.981, 5e-4);
  // without damping t_c = pi sqrt(m_ij / k) and e = 1
  m.viscosity = 0;
  EXPECT_NEAR(m.contact_duration(mA / 2), std::numbers::pi * std::sqrt(mA / 2 / 5e8), 1e-20);
  EXPECT_EQ(m.restitution(mA / 2), 1.0);
  EXPECT_NO_THROW(m.validate());
}

TEST(Material, ValidateNamesTheParameter) {
  auto msg = [](Material m) {
    try {
      m.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  Material m;
  m.density = 0;
  EXPECT_NE(msg(m).find("density"), std::string::npos);
  m = Material{};
  m.stiffness = std::nan("");
  EXPECT_NE(msg(m).find("stiffness"), std::string::npos);
  m = Material{};
  m.viscosity = -1;
  EXPECT_NE(msg(m).find("viscosity"), std::string::npos);
  m = Material{};
  m.background_viscosity = std::numeric_limits<double>::infinity();
  EXPECT_NE(msg(m).find("background_viscosity"), std::string::npos);
}

TEST(ContactLaw, LinearSpringDashpot) {
  Material m;
  m.stiffness = 2e8;
  m.viscosity = 0.5;
  const LinearSpringDashpot law(m);
  const PairData pd{1e-3, 1e-3, 1.0, 1.0};
  // normal_force(delta, v_rel . d, 1/|d|): d(delta)/dt = -(v_rel . d)/|d|
  EXPECT_DOUBLE_EQ(law.normal_force(1e-5, 0, 1.0, pd), 2e3);
  EXPECT_DOUBLE_EQ(law.normal_force(1e-5, -8.0, 0.5, pd), 2e3 + 2.0);
  EXPECT_DOUBLE_EQ(law.normal_force(1e-5, 4.0, 1.0, pd), 2e3 - 2.0);
  EXPECT_DOUBLE_EQ(law.elastic_force(1e-5), 2e3);
  EXPECT_DOUBLE_EQ(law.potential(1e-5), 0.5 * 2e8 * 1e-10);
  EXPECT_DOUBLE_EQ(law.stiffness(), 2e8);
  EXPECT_DOUBLE_EQ(law.reduced(1e5, 1e-3), 2.0 * 1e-3 * 1e5 / 2e8);
  EXPECT_EQ(law.elastic_only().gamma, 0.0);
}

TEST(Particles, PermuteMovesEveryField) {
  Particles p;
  p.resize(4);
  for (int i = 0; i < 4; ++i) {
    p.position[i] = {double(i), 0, 0};
    p.velocity[i] = {0, double(i), 0};
    p.force[i] = {0, 0, double(i)};
    p.radius[i] = i + 1;
    p.inv_mass[i] = 10 + i;
    p.species[i] = i % 2;
    p.id[i] = 100 + i;
  }
  p.permute({2, 0, 3, 1});
  const int old[] = {2, 0, 3, 1};
  for (int s = 0; s < 4; ++s) {
    const int i = old[s];
    EXPECT_EQ(p.position[s].x, i);
    EXPECT_EQ(p.velocity[s].y, i);
    EXPECT_EQ(p.force[s].z, i);
    EXPECT_EQ(p.radius[s], i + 1);
    EXPECT_EQ(p.inv_mass[s], 10 + i);
    EXPECT_EQ(p.species[s], i % 2);
    EXPECT_EQ(p.id[s], 100 + i);
  }
}
