// Periodic linked cells over the particles of a pore analysis, for clearance queries: the
// distance from a point to the nearest particle surface. Private to src/pores.
#pragma once
#include <cstdint>
#include <vector>

#include "granmix/box.hpp"
#include "granmix/vec3.hpp"

namespace granmix::pores_detail {

/// Linked cells of about one mean particle spacing (at most 256 per axis) over wrapped centres
/// x with radii r. Keeps references to box, x and r: they must outlive the grid.
class ClearanceGrid {
 public:
  ClearanceGrid(const Box& box, const std::vector<Vec3>& x, const std::vector<double>& r);

  /// min(limit, distance from z to the nearest particle surface over all periodic images,
  /// i.e. min_j |minimum_image(z - c_j)| - r_j). Cells are visited in growing rings around z
  /// until no farther particle can beat the best value, so that a huge trial sphere is cut
  /// down by its nearest particle without scanning the box. Not thread-safe (the visit stamps
  /// are shared between queries).
  double clearance(const Vec3& z0, double limit) const;

 private:
  int wrap(int v, int d) const { return ((v % n_[d]) + n_[d]) % n_[d]; }
  std::size_t flat(int a, int b, int c) const { return (std::size_t(a) * n_[1] + b) * n_[2] + c; }
  std::uint32_t index(const Vec3& p) const;

  const Box& box_;
  const std::vector<Vec3>& x_;
  const std::vector<double>& r_;
  double r_max_ = 0;
  int n_[3];
  double h_[3];
  std::vector<std::uint32_t> start_, items_;  // particles of cell c: items_[start_[c] .. start_[c+1])
  mutable std::vector<std::uint32_t> stamp_;  // cell visited in query epoch_
  mutable std::uint32_t epoch_ = 0;
};

}  // namespace granmix::pores_detail
