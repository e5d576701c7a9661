// Verlet (skin) neighbour list on top of any detector.
#pragma once
#include <memory>
#include <span>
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
/// edge, which the displacement check sees: the list is then rebuilt, never used stale. Each
/// pair stores the periodic image it was found in (code 0..26, see image_shift), so the force
/// loop needs no minimum-image rounding.
///
/// Pairs are grouped by an owner particle (compressed sparse rows): the pairs owned by i are
/// pairs()[k], k in [offsets()[i], offsets()[i+1]), each with pairs()[k].i == i; the owner is
/// the smaller particle of the pair (the smaller index among equal radii), so each fine owns
/// its pairs with the coarse particles: a traversal in owner order streams the fines in storage
/// order while the few coarse particles stay in cache. The force loop keeps the force on the
/// owner in registers when rows are long; rows() lists the owners with at least one pair.
class NeighborList {
 public:
  /// `near_fraction` in (0, 1) enables the near list (below) with skin near_fraction * skin;
  /// 0 or >= 1 disables it (near() is then the list itself).
  NeighborList(std::unique_ptr<Detector> det, double skin, double near_fraction = 0.0);
  /// Rebuilds if the list may have become invalid (or `force`); returns true if it rebuilt.
  /// A rebuild wraps p.position into the box first.
  bool update(const Box& box, Particles& p, bool force = false);
  const std::vector<Pair>& pairs() const { return pairs_; }
  /// Image code of each pair: x_i - x_j + image_shift(code, L) is the separation.
  const std::vector<std::uint8_t>& images() const { return images_; }
  /// CSR row starts, size N + 1 (pairs of particle i: [offsets()[i], offsets()[i+1])).
  const std::vector<std::uint32_t>& offsets() const { return offsets_; }
  /// Particles that own at least one pair, ascending.
  const std::vector<std::uint32_t>& rows() const { return rows_; }

  /// The near list: the pairs of this list closer than r_i + r_j + near skin, same rows and
  /// images, refreshed from this list (no detection, no wrap) whenever a pair may have closed
  /// the near skin since its last refresh. It holds every touching pair whenever update() has
  /// returned, so the force loop runs over it: on a static mixture of rattling fines most list
  /// pairs are far from touching (W2: 55k list pairs, 24k near pairs at a quarter of the skin).
  struct View {
    const std::vector<Pair>& pairs;
    const std::vector<std::uint8_t>& images;
    const std::vector<std::uint32_t>& offsets;
    const std::vector<std::uint32_t>& rows;
  };
  View near() const;
  bool near_enabled() const { return near_fraction_ > 0 && near_fraction_ < 1 && skin_ > 0; }
  double near_skin() const { return near_enabled() ? near_fraction_ * skin_ : skin_; }
  std::size_t near_rebuilds() const { return near_rebuilds_; }
  /// O(N) displacement checks so far (outer and near list): the updates the bounds did not spare.
  std::size_t displacement_checks() const { return displacement_checks_; }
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
  /// build stay below half the skin budget, update() skips its O(N) displacement check. A full
  /// check measures the largest displacement, which then replaces the sum, so checks stay rare
  /// while the particles move less than their bounds say. An update() without a report since
  /// the previous one makes the sum unknown (checked in full until a check measures it), so a
  /// stepper that reports nothing is always checked in full.
  void report_motion_bound(double d) { pending_bound_ = d; have_pending_ = true; }
  /// Threads of the displacement check and of the near list's refresh (the System sets its
  /// step_threads() before each update); the list is the same for any number.
  void set_threads(int n) { threads_ = n < 1 ? 1 : n; }

 private:
  void group_by_first(std::span<const double> radius);
  void build_near(const Box& box, const Particles& p);
  std::unique_ptr<Detector> det_;
  double skin_;
  bool built_ = false;
  std::size_t rebuilds_ = 0;
  std::vector<Pair> pairs_;
  std::vector<std::uint8_t> images_;
  std::vector<std::uint32_t> offsets_;
  std::vector<Pair> scratch_;             // detector output, before grouping
  std::vector<std::uint32_t> fill_;
  std::vector<std::uint32_t> rows_;
  double near_fraction_ = 0.0;
  std::vector<Pair> npairs_;  // the near list and its build state
  std::vector<std::uint8_t> nimages_;
  std::vector<std::uint32_t> noffsets_, nrows_;
  int threads_ = 1;
  std::vector<std::uint8_t> near_flag_;  // the threaded build's marks, one per list pair
  std::vector<Vec3> xn0_;
  Vec3 Ln0_;
  double nmax_cut_ = 0.0, nmotion_sum_ = 0.0;
  std::size_t near_rebuilds_ = 0;
  std::size_t displacement_checks_ = 0;
  std::vector<Vec3> x0_;
  Vec3 L0_;
  double max_cut_ = 0.0;
  // bounds on the largest peculiar displacement since the last build (outer) and the last
  // near refresh (near): reported bounds summed (inf = unknown), or the last measured one
  double motion_sum_ = 0.0;
  Vec3 Lprev_{1, 1, 1};  // box at the previous update
  double pending_bound_ = 0.0;
  bool have_pending_ = false;
};

}  // namespace granmix
