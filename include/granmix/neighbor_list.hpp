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
class NeighborList {
 public:
  NeighborList(std::unique_ptr<Detector> det, double skin);
  /// Rebuilds if the list may have become invalid (or `force`); returns true if it rebuilt.
  bool update(const Box& box, const Particles& p, bool force = false);
  const std::vector<Pair>& pairs() const { return pairs_; }
  double skin() const { return skin_; }
  void set_skin(double s) { skin_ = s; built_ = false; }
  std::size_t rebuilds() const { return rebuilds_; }
  Detector& detector() { return *det_; }
  std::size_t memory_bytes() const;
  void invalidate() { built_ = false; }

 private:
  std::unique_ptr<Detector> det_;
  double skin_;
  bool built_ = false;
  std::size_t rebuilds_ = 0;
  std::vector<Pair> pairs_;
  std::vector<Vec3> x0_;
  Vec3 L0_;
  double max_cut_ = 0.0;
};

}  // namespace granmix
