// Particle data as structure of arrays: every field is one contiguous array.
#pragma once
#include <cstdint>
#include <vector>

#include "granmix/vec3.hpp"

namespace granmix {

enum Species : std::int32_t { kSpeciesA = 0, kSpeciesB = 1 };

/// Contact type of a pair by species: 0 = AA, 1 = AB, 2 = BB.
inline int contact_type(std::int32_t si, std::int32_t sj) { return (si != 0) + (sj != 0); }

/// Structure of arrays. Velocities are peculiar (relative to the affine field of the box).
/// `id` maps the current storage slot to the particle's index in the input (snapshot) order,
/// so that spatial re-sorting never changes what outputs call particle i.
struct Particles {
  std::vector<Vec3> position;      ///< m, wrapped into the box
  std::vector<Vec3> velocity;      ///< m/s, relative to the affine field
  std::vector<Vec3> force;         ///< N, total force of the last evaluation
  std::vector<double> radius;      ///< m
  std::vector<double> inv_mass;    ///< 1/kg (0 would pin a particle)
  std::vector<std::int32_t> species;
  std::vector<std::int64_t> id;
  /// Rotation, only in a frictional system (Material::frictional(); otherwise both empty and
  /// never touched): angular velocity (rad/s) and the torque (N m) of the last evaluation.
  /// Solid spheres: moment of inertia I = (2/5) m r^2 (inv_inertia()).
  std::vector<Vec3> omega;
  std::vector<Vec3> torque;

  bool rotates() const { return !omega.empty(); }
  /// 1 / I of a solid sphere, I = (2/5) m r^2.
  double inv_inertia(std::size_t i) const { return 2.5 * inv_mass[i] / (radius[i] * radius[i]); }
  void enable_rotation() { omega.resize(size()); torque.resize(size()); }

  std::size_t size() const { return position.size(); }
  void resize(std::size_t n) {
    position.resize(n); velocity.resize(n); force.resize(n);
    radius.resize(n); inv_mass.resize(n); species.resize(n); id.resize(n);
    if (rotates()) enable_rotation();
  }
  /// Applies a permutation: new slot s holds old slot perm[s].
  void permute(const std::vector<std::uint32_t>& perm);
};

}  // namespace granmix
