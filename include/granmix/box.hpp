// Orthorhombic, fully periodic simulation box with a homogeneous diagonal deformation.
#pragma once
#include <cmath>
#include <stdexcept>

#include "granmix/vec3.hpp"

namespace granmix {

/// Periodic box [0, L_x) x [0, L_y) x [0, L_z) (m). The box may deform with a diagonal
/// true strain rate (1/s): dL_k/dt = strain_rate_k * L_k. Positions then follow the affine
/// field x_k -> x_k * L_k'/L_k and particle velocities are stored relative to it
/// (MercuryDPM-style strain-controlled periodic box, the paper's protocol).
class Box {
 public:
  Box() = default;
  explicit Box(const Vec3& lengths) { set_lengths(lengths); }

  const Vec3& lengths() const { return L_; }
  const Vec3& inverse_lengths() const { return invL_; }
  double volume() const { return L_.x * L_.y * L_.z; }
  double min_length() const { return std::fmin(L_.x, std::fmin(L_.y, L_.z)); }

  void set_lengths(const Vec3& L) {
    if (!(L.x > 0 && L.y > 0 && L.z > 0) || !std::isfinite(L.x) || !std::isfinite(L.y) ||
        !std::isfinite(L.z))
      throw std::invalid_argument("box: every edge length must be finite and > 0");
    L_ = L;
    invL_ = {1.0 / L.x, 1.0 / L.y, 1.0 / L.z};
  }

  /// Minimum-image separation vector for a raw difference d = x_i - x_j.
  Vec3 minimum_image(Vec3 d) const {
    d.x -= L_.x * std::nearbyint(d.x * invL_.x);
    d.y -= L_.y * std::nearbyint(d.y * invL_.y);
    d.z -= L_.z * std::nearbyint(d.z * invL_.z);
    return d;
  }

  /// Minimum image for a difference of two wrapped positions (|d_k| < L_k): two compares, no
  /// rounding call, for the hot force loop.
  Vec3 minimum_image_wrapped(Vec3 d) const {
    for (int k = 0; k < 3; ++k) {
      const double h = 0.5 * L_[k];
      if (d[k] > h) d[k] -= L_[k];
      else if (d[k] < -h) d[k] += L_[k];
    }
    return d;
  }

  /// Wraps a position into [0, L) on every axis.
  Vec3 wrap(Vec3 p) const {
    for (int k = 0; k < 3; ++k) {
      double v = p[k] - L_[k] * std::floor(p[k] * invL_[k]);
      if (v >= L_[k]) v -= L_[k];  // floor rounding at the upper edge
      if (v < 0) v = 0;
      p[k] = v;
    }
    return p;
  }

  /// Diagonal true strain rate (1/s); negative components compress.
  const Vec3& strain_rate() const { return rate_; }
  void set_strain_rate(const Vec3& r) { rate_ = r; }
  void set_isotropic_strain_rate(double r) { rate_ = {r, r, r}; }

  /// Velocity of the affine field at a separation d (m/s): eps_dot * d.
  Vec3 affine_velocity(const Vec3& d) const { return cmul(rate_, d); }

 private:
  Vec3 L_{1, 1, 1};
  Vec3 invL_{1, 1, 1};
  Vec3 rate_{0, 0, 0};
};

}  // namespace granmix
