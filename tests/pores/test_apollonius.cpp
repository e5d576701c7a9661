// Closed-form pore spheres, throat circles and solid angles (src/pores/apollonius.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "granmix/pores.hpp"

using namespace granmix;

namespace {
const double kSqrt2 = std::sqrt(2.0), kSqrt3 = std::sqrt(3.0);

Vec3 unit(const Vec3& v) { return v / norm(v); }

/// Random rotation (QR of a Gaussian matrix is overkill: compose three axis rotations).
struct Rotation {
  double m[3][3];
  explicit Rotation(std::mt19937& g) {
    std::uniform_real_distribution<double> u(0, 2 * std::numbers::pi);
    const double a = u(g), b = u(g), c = u(g);
    const double Rz[3][3] = {{std::cos(a), -std::sin(a), 0}, {std::sin(a), std::cos(a), 0}, {0, 0, 1}};
    const double Ry[3][3] = {{std::cos(b), 0, std::sin(b)}, {0, 1, 0}, {-std::sin(b), 0, std::cos(b)}};
    const double Rx[3][3] = {{1, 0, 0}, {0, std::cos(c), -std::sin(c)}, {0, std::sin(c), std::cos(c)}};
    double t[3][3] = {};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        for (int k = 0; k < 3; ++k) t[i][j] += Rz[i][k] * Ry[k][j];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        m[i][j] = 0;
        for (int k = 0; k < 3; ++k) m[i][j] += t[i][k] * Rx[k][j];
      }
  }
  Vec3 operator()(const Vec3& v) const {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
  }
};
}  // namespace

TEST(TangentSphere, RegularTetrahedronOfTouchingSpheres) {
  // Paper appendix A: vertices R(+-1, 0, -1/sqrt2), R(0, +-1, 1/sqrt2); hole (sqrt(3/2)-1) R.
  const double R = 1.5e-3;
  const std::array<Vec3, 4> c{Vec3{R, 0, -R / kSqrt2}, Vec3{-R, 0, -R / kSqrt2},
                              Vec3{0, R, R / kSqrt2}, Vec3{0, -R, R / kSqrt2}};
  const auto s = tangent_sphere(c, {R, R, R, R});
  ASSERT_TRUE(s.valid);
  EXPECT_NEAR(s.radius / R, std::sqrt(1.5) - 1, 1e-14);
  EXPECT_NEAR(norm(s.centre) / R, 0, 1e-14);
}

TEST(TangentSphere, UnequalRadiiAreTangent) {
  std::mt19937 g(7);
  std::uniform_real_distribution<double> ur(0.1, 1.0), uc(-1, 1);
  const std::array<Vec3, 4> dirs{unit({1, 1, 1}), unit({1, -1, -1}), unit({-1, 1, -1}), unit({-1, -1, 1})};
  for (int trial = 0; trial < 200; ++trial) {
    Rotation rot(g);
    const Vec3 x0{uc(g), uc(g), uc(g)};
    const double rho0 = 0.3 * ur(g);
    std::array<Vec3, 4> c;
    std::array<double, 4> r;
    for (int k = 0; k < 4; ++k) {
      r[k] = ur(g);
      // Directions perturbed so that the tetrahedron is irregular but still contains x0.
      const Vec3 d = unit(dirs[k] + 0.3 * Vec3{uc(g), uc(g), uc(g)});
      c[k] = x0 + (r[k] + rho0) * rot(d);
    }
    const auto s = tangent_sphere(c, r);
    ASSERT_TRUE(s.valid) << trial;
    EXPECT_NEAR(s.radius, rho0, 1e-12) << trial;
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(norm(s.centre - c[k]) - r[k], s.radius, 1e-12) << trial;
  }
}

TEST(TangentSphere, ClosedAndFlatConfigurations) {
  // Edge 1, radius 1: the spheres cover the centre, no void sphere.
  const std::array<Vec3, 4> c{Vec3{0.5, 0, -0.5 / kSqrt2}, Vec3{-0.5, 0, -0.5 / kSqrt2},
                              Vec3{0, 0.5, 0.5 / kSqrt2}, Vec3{0, -0.5, 0.5 / kSqrt2}};
  const auto closed = tangent_sphere(c, {1, 1, 1, 1});
  EXPECT_FALSE(closed.valid);
  EXPECT_EQ(closed.radius, 0);
  const std::array<Vec3, 4> flat{Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{1, 1, 0}};
  const auto f = tangent_sphere(flat, {0.1, 0.1, 0.1, 0.1});
  EXPECT_FALSE(f.valid);
  EXPECT_EQ(f.radius, 0);
  EXPECT_TRUE(std::isfinite(f.centre.x));
}

TEST(TangentSphere, CubeCornerTetrahedronGivesCubicHole) {
  // Corner tetrahedron of a cube of touching spheres: its tangent sphere is the cube's
  // (sqrt3 - 1) R hole, centred outside the tetrahedron.
  const double R = 1;
  const std::array<Vec3, 4> c{Vec3{0, 0, 0}, Vec3{2, 0, 0}, Vec3{0, 2, 0}, Vec3{0, 0, 2}};
  const auto s = tangent_sphere(c, {R, R, R, R});
  ASSERT_TRUE(s.valid);
  EXPECT_NEAR(s.radius, kSqrt3 - 1, 1e-14);
  EXPECT_NEAR(norm(s.centre - Vec3{1, 1, 1}), 0, 1e-14);
}

TEST(TangentCircle, TouchingTriangleAndSquareHalf) {
  const double R = 2e-3;
  const std::array<Vec3, 3> tri{Vec3{0, 0, 0}, Vec3{2 * R, 0, 0}, Vec3{R, kSqrt3 * R, 0}};
  const auto t = tangent_circle(tri, {R, R, R});
  ASSERT_TRUE(t.valid);
  EXPECT_NEAR(t.radius / R, 2 / kSqrt3 - 1, 1e-14);
  EXPECT_NEAR(std::fabs(t.normal.z), 1, 1e-15);
  // Half a square of touching spheres: the square throat (sqrt2 - 1) R at the square centre.
  const std::array<Vec3, 3> sq{Vec3{0, 0, 0}, Vec3{0, 2 * R, 0}, Vec3{0, 2 * R, 2 * R}};
  const auto s = tangent_circle(sq, {R, R, R});
  ASSERT_TRUE(s.valid);
  EXPECT_NEAR(s.radius / R, kSqrt2 - 1, 1e-14);
  EXPECT_NEAR(norm(s.centre - Vec3{0, R, R}) / R, 0, 1e-14);
  EXPECT_NEAR(std::fabs(s.normal.x), 1, 1e-15);
}

TEST(TangentCircle, UnequalRadiiAreTangentInThePlane) {
  std::mt19937 g(11);
  std::uniform_real_distribution<double> ur(0.1, 1.0), uc(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    Rotation rot(g);
    const Vec3 x0{uc(g), uc(g), uc(g)};
    const double rho0 = 0.3 * ur(g);
    std::array<Vec3, 3> c;
    std::array<double, 3> r;
    for (int k = 0; k < 3; ++k) {
      r[k] = ur(g);
      const double a = 2 * std::numbers::pi * k / 3 + 0.4 * uc(g);
      c[k] = x0 + (r[k] + rho0) * rot(Vec3{std::cos(a), std::sin(a), 0});
    }
    const auto t = tangent_circle(c, r);
    ASSERT_TRUE(t.valid) << trial;
    EXPECT_NEAR(t.radius, rho0, 1e-12) << trial;
    EXPECT_NEAR(norm(t.centre - x0), 0, 1e-12) << trial;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(dot(t.normal, c[k] - t.centre), 0, 1e-12);
  }
}

TEST(TangentCircle, ClosedAndCollinear) {
  const std::array<Vec3, 3> tri{Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0.5, std::sqrt(0.75), 0}};
  EXPECT_FALSE(tangent_circle(tri, {0.7, 0.7, 0.7}).valid);  // circumradius 0.577 < 0.7
  const std::array<Vec3, 3> line{Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{2, 0, 0}};
  const auto l = tangent_circle(line, {0.1, 0.1, 0.1});
  EXPECT_FALSE(l.valid);
  EXPECT_EQ(l.radius, 0);
}

TEST(SolidAngle, OctantAndRegularTetrahedron) {
  EXPECT_NEAR(solid_angle({0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {0, 0, 3}), std::numbers::pi / 2, 1e-15);
  const Vec3 a{1, 0, -1 / kSqrt2}, b{-1, 0, -1 / kSqrt2}, c{0, 1, 1 / kSqrt2}, d{0, -1, 1 / kSqrt2};
  EXPECT_NEAR(solid_angle(a, b, c, d), std::acos(23.0 / 27.0), 1e-14);
  // A vertex just below a triangle that surrounds it sees almost a half space (2 pi): the
  // denominator of the formula is negative there and atan2 keeps the right branch.
  EXPECT_NEAR(solid_angle({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, -1, 1e-9}), 2 * std::numbers::pi, 1e-8);
}
