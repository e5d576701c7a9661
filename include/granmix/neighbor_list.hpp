// Verlet (skin) neighbour list on top of any detector.
#pragma once
#include <memory>
#include <vector>

#include "granmix/detector.hpp"
#include "granmix/particles.hpp"

namespace granmix {

/// Keeps all pairs closer than r_i + r_j + skin. The list stays valid while no pair can have
/// closed the skin: it is rebuilt when twice the largest peculiar displacement since the last
/// build, plus the affine shrink of the longest cut-off, exceeds the skin.
/// skin = 0 rebuilds every step (plain detection).
///
/// Positions are wrapped into the box only when the list is rebuilt; in between they may leave
/// [0, L) by up to half the skin. A caller that wraps a position itself makes it jump by a box
/// edge, which the displacement check sees: the list is then rebuilt, never used stale. Each pair stores the periodic image it was found in (code
/// 0..26, see image_shift), so the force loop needs no minimum-image rounding.
class NeighborList {
 public:
  NeighborList(std::unique_ptr<Detector> det, double skin);
  /// Rebuilds if the list may have become invalid (or `force`); returns true if it rebuilt.
  /// A rebuild wraps p.position into the box first.
  bool update(const Box& box, Particles& p, bool force = false);
  const std::vector<Pair>& pairs() const { return pairs_; }
  /// Image code of each pair: x_i - x_j + image_shift(code, L) is the separation.
  const std::vector<std::uint8_t>& images() const { return images_; }
  /// Shift (m) of image code c = (n_x+1) + 3 (n_y+1) + 9 (n_z+1): (n_x L_x, n_y L_y, n_z L_z).
  static Vec3 image_shift(int code, const Vec3& L) {
    return {double(code % 3 - 1) * L.x, double((code / 3) % 3 - 1) * L.y, double(code / 9 - 1) * L.z};
  }
  double skin() const { return skin_; }
  void set_skin(double s) { skin_ = s; built_ = false; }
  std::size_t rebuilds() const { return rebuilds_; }
  Detector& detector() { return *det_; }
  std::size_t memory_bytes() const;
  void invalidate() { built_ = false; }
  /// A stepper may report, before each update(), an upper bound (m) on how far any particle
  /// moved (peculiar motion) since the previous update. While the bounds summed since the last
  /// build stay below half the skin budget, update() skips its O(N) displacement check. An
  /// update() without a report since the previous one disables the shortcut until the next
  /// build, so a stepper that reports nothing is always checked in full.
  void report_motion_bound(double d) { pending_bound_ = d; have_pending_ = true; }

 private:
  std::unique_ptr<Detector> det_;
  double skin_;
  bool built_ = false;
  std::size_t rebuilds_ = 0;
  std::vector<Pair> pairs_;
  std::vector<std::uint8_t> images_;
  std::vector<Vec3> x0_;
  Vec3 L0_;
  double max_cut_ = 0.0;
  double motion_sum_ = 0.0;   // sum of reported bounds since the last build (inf = unknown)
  double pending_bound_ = 0.0;
  bool have_pending_ = false;
};

}  // namespace granmix
