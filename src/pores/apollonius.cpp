// Closed-form pore-body spheres, throat circles and solid angles (docs/pores.md, "Formulas").
//
// Apollonius' problem (a sphere/circle tangent to given spheres/circles) with all tangencies
// external: subtracting the tangency condition |x - c_0|^2 = (r_0 + rho)^2 from the others
// leaves a linear system in x whose solution is affine in rho, x = u + v rho; inserting it in
// the first condition gives one quadratic in rho. This is the classical algebraic solution of
// Apollonius' problem (e.g. Coxeter, "The problem of Apollonius", Amer. Math. Monthly 75 (1968)
// 5-15; in 3D the same elimination, as used for the inscribed pore sphere of a Delaunay
// tetrahedron by Reboul, Vincens & Cambou, Granular Matter 10 (2008) 457-468, and for the
// throat circle of a facet by the pore-network engine of Yade, Chareyre et al. 2012).
#include <CGAL/Exact_rational.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "granmix/pores.hpp"

namespace granmix {
namespace {

/// Real roots of A rho^2 + 2 B rho + C = 0 (numerically stable form); returns their number.
int quadratic_roots(double A, double B, double C, double scale, double out[2]) {
  // |A| is dimensionless (|v|^2 - 1); treat it as 0 when it is at rounding level.
  if (std::fabs(A) < 1e-12) {
    if (std::fabs(B) < 1e-300 * scale) return 0;
    out[0] = -C / (2 * B);
    return 1;
  }
  double disc = B * B - A * C;
  // A double root may come out slightly negative through rounding.
  const double tol = 1e-12 * std::max(B * B, std::fabs(A * C));
  if (disc < 0) {
    if (disc < -tol) return 0;
    disc = 0;
  }
  const double q = -(B + std::copysign(std::sqrt(disc), B));
  if (q == 0) {  // B = 0 and disc = 0, hence C = 0: double root at 0
    out[0] = 0;
    return 1;
  }
  out[0] = q / A;
  out[1] = C / q;
  if (out[1] < out[0]) std::swap(out[0], out[1]);
  return 2;
}

/// Chooses among the roots: r_i + rho >= 0 for every i is required (the squared equations also
/// admit "internally tangent" spheres); of the remaining roots the one whose centre lies in the
/// simplex wins, else the smaller one. Returns the index into roots or -1.
template <class InsideFn>
int choose_root(const double* roots, int n, double r_min, double scale, InsideFn inside) {
  int best = -1;
  bool best_inside = false;
  for (int k = 0; k < n; ++k) {
    const double rho = roots[k];
    if (!std::isfinite(rho) || rho + r_min < -1e-12 * scale) continue;
    const bool in = inside(rho);
    if (best < 0 || (in && !best_inside) || (in == best_inside && rho < roots[best])) {
      best = k;
      best_inside = in;
    }
  }
  return best;
}


/// Solves 2 (c_i - c_0) . x = |c_i - c_0|^2 - r_i^2 + r_0^2 - 2 (r_i - r_0) rho (i = 1..3) as
/// x = u + v rho, x relative to c_0, by Cramer's rule in number type T. Returns false if the
/// centres are exactly coplanar.
template <class T>
bool solve_affine(const std::array<Vec3, 4>& c, const std::array<double, 4>& r, Vec3& u, Vec3& v) {
  T m[3][3], b[3], d[3];
  for (int i = 0; i < 3; ++i) {
    T n2 = 0;
    for (int k = 0; k < 3; ++k) {
      const T pk = T(c[i + 1][k]) - T(c[0][k]);
      m[i][k] = 2 * pk;
      n2 += pk * pk;
    }
    const T ri = r[i + 1], r0 = r[0];
    b[i] = n2 - ri * ri + r0 * r0;
    d[i] = -2 * (ri - r0);
  }
  const T c00 = m[1][1] * m[2][2] - m[1][2] * m[2][1];
  const T c01 = m[1][2] * m[2][0] - m[1][0] * m[2][2];
  const T c02 = m[1][0] * m[2][1] - m[1][1] * m[2][0];
  const T det = m[0][0] * c00 + m[0][1] * c01 + m[0][2] * c02;
  if (det == 0) return false;
  // Inverse of m = adjugate / det (columns of the adjugate are the cofactor vectors).
  const T inv[3][3] = {
      {c00, m[0][2] * m[2][1] - m[0][1] * m[2][2], m[0][1] * m[1][2] - m[0][2] * m[1][1]},
      {c01, m[0][0] * m[2][2] - m[0][2] * m[2][0], m[0][2] * m[1][0] - m[0][0] * m[1][2]},
      {c02, m[0][1] * m[2][0] - m[0][0] * m[2][1], m[0][0] * m[1][1] - m[0][1] * m[1][0]}};
  for (int k = 0; k < 3; ++k) {
    T uk = 0, vk = 0;
    for (int i = 0; i < 3; ++i) uk += inv[k][i] * b[i], vk += inv[k][i] * d[i];
    u[k] = CGAL::to_double(uk / det);
    v[k] = CGAL::to_double(vk / det);
  }
  return true;
}

}  // namespace

TangentSphere tangent_sphere(const std::array<Vec3, 4>& c, const std::array<double, 4>& r) {
  TangentSphere out;
  out.centre = 0.25 * (c[0] + c[1] + c[2] + c[3]);
  // Work relative to c_0 to avoid cancellation: p_i = c_i - c_0.
  const Vec3 p1 = c[1] - c[0], p2 = c[2] - c[0], p3 = c[3] - c[0];
  const double scale = std::max({norm(p1), norm(p2), norm(p3)});
  const double vol6 = dot(p1, cross(p2, p3));
  Vec3 u, v;
  // Well-shaped tetrahedra in double precision; slivers (nearly coplanar centres, whose
  // double-precision solution would lose digits in proportion to their flatness) in exact
  // rational arithmetic, rounded once at the end.
  if (std::fabs(vol6) > 1e-6 * norm(p1) * norm(p2) * norm(p3)) {
    if (!solve_affine<double>(c, r, u, v)) return out;
  } else if (!solve_affine<CGAL::Exact_rational>(c, r, u, v)) {
    return out;  // exactly flat
  }
  // |u + v rho|^2 = (r_0 + rho)^2.
  const double A = norm2(v) - 1, B = dot(u, v) - r[0], C = norm2(u) - r[0] * r[0];
  double roots[2];
  const int n = quadratic_roots(A, B, C, scale, roots);
  const double r_min = *std::min_element(r.begin(), r.end());
  // Barycentric inside test of x = u + v rho in the tetrahedron (0, p1, p2, p3).
  auto inside = [&](double rho) {
    const Vec3 x = u + v * rho;
    const double l1 = dot(x, cross(p2, p3)) / vol6;
    const double l2 = dot(p1, cross(x, p3)) / vol6;
    const double l3 = dot(p1, cross(p2, x)) / vol6;
    const double tol = -1e-9;
    return l1 >= tol && l2 >= tol && l3 >= tol && 1 - l1 - l2 - l3 >= tol;
  };
  const int k = choose_root(roots, n, r_min, scale, inside);
  if (k < 0) return out;
  const double rho = roots[k];
  out.centre = c[0] + u + v * rho;
  if (rho > 0) {
    out.radius = rho;
    out.valid = true;
  }
  return out;
}

TangentCircle tangent_circle(const std::array<Vec3, 3>& c, const std::array<double, 3>& r) {
  TangentCircle out;
  out.centre = (c[0] + c[1] + c[2]) / 3.0;
  const Vec3 w1 = c[1] - c[0], w2 = c[2] - c[0];
  const Vec3 n = cross(w1, w2);
  const double l1 = norm(w1), l2 = norm(w2), ln = norm(n);
  if (!(ln > 1e-13 * l1 * l2)) return out;  // collinear centres
  out.normal = n / ln;
  // Orthonormal frame of the plane: e1 along w1, e2 = normal x e1.
  const Vec3 e1 = w1 / l1, e2 = cross(out.normal, e1);
  const double x1 = l1;                            // p1 = (x1, 0)
  const double x2 = dot(w2, e1), y2 = dot(w2, e2);  // p2 = (x2, y2), y2 > 0
  // Rows 2 p_i . X = |p_i|^2 - r_i^2 + r_0^2 - 2 (r_i - r_0) rho, i = 1, 2.
  const double b1 = x1 * x1 - r[1] * r[1] + r[0] * r[0];
  const double b2 = x2 * x2 + y2 * y2 - r[2] * r[2] + r[0] * r[0];
  const double d1 = -2 * (r[1] - r[0]), d2 = -2 * (r[2] - r[0]);
  // Triangular system: 2 x1 X = rhs1; 2 x2 X + 2 y2 Y = rhs2.
  const double ux = b1 / (2 * x1), vx = d1 / (2 * x1);
  const double uy = (b2 - 2 * x2 * ux) / (2 * y2), vy = (d2 - 2 * x2 * vx) / (2 * y2);
  const double A = vx * vx + vy * vy - 1, B = ux * vx + uy * vy - r[0],
               C = ux * ux + uy * uy - r[0] * r[0];
  double roots[2];
  const double scale = std::max(l1, l2);
  const int n_roots = quadratic_roots(A, B, C, scale, roots);
  const double r_min = std::min({r[0], r[1], r[2]});
  const double area2 = x1 * y2;  // twice the triangle area
  auto inside = [&](double rho) {
    const double X = ux + vx * rho, Y = uy + vy * rho;
    // Barycentric coordinates in the triangle (0,0), (x1,0), (x2,y2).
    const double l_2 = Y * x1 / area2;
    const double l_1 = (X * y2 - Y * x2) / area2;
    const double tol = -1e-9;
    return l_1 >= tol && l_2 >= tol && 1 - l_1 - l_2 >= tol;
  };
  const int k = choose_root(roots, n_roots, r_min, scale, inside);
  if (k < 0) return out;
  const double rho = roots[k];
  out.centre = c[0] + (ux + vx * rho) * e1 + (uy + vy * rho) * e2;
  if (rho > 0) {
    out.radius = rho;
    out.valid = true;
  }
  return out;
}

double solid_angle(const Vec3& p, const Vec3& a0, const Vec3& b0, const Vec3& c0) {
  // Van Oosterom & Strackee, IEEE Trans. Biomed. Eng. BME-30 (1983) 125-126:
  // tan(Omega/2) = |a.(b x c)| / (abc + (a.b)c + (a.c)b + (b.c)a).
  const Vec3 a = a0 - p, b = b0 - p, c = c0 - p;
  const double la = norm(a), lb = norm(b), lc = norm(c);
  const double num = std::fabs(dot(a, cross(b, c)));
  const double den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
  return 2 * std::atan2(num, den);
}

}  // namespace granmix
