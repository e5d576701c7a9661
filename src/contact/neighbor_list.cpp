#include "granmix/neighbor_list.hpp"

#include <algorithm>
#include <cmath>

namespace granmix {

NeighborList::NeighborList(std::unique_ptr<Detector> det, double skin) : det_(std::move(det)), skin_(skin) {}

std::size_t NeighborList::memory_bytes() const {
  return (pairs_.capacity() + scratch_.capacity()) * sizeof(Pair) + images_.capacity() +
         (offsets_.capacity() + fill_.capacity() + rows_.capacity()) * sizeof(std::uint32_t) + x0_.capacity() * sizeof(Vec3) +
         det_->memory_bytes();
}

void NeighborList::group_by_first(std::span<const double> radius) {
  // The row owner of a pair is its smaller particle (the smaller index among equals): pairs of
  // a fine with coarse particles are then visited fine by fine, in storage order, with the few
  // coarse particles cache-resident (owning them by the coarse particle measured 15% slower on
  // W2). Counting sort by owner, stable within a row; rows_ lists the non-empty rows.
  const std::size_t n = radius.size();
  auto owner = [&](const Pair& q) {
    const bool i_first = radius[q.i] < radius[q.j] || (radius[q.i] == radius[q.j] && q.i < q.j);
    return i_first ? q : Pair{q.j, q.i};
  };
  offsets_.assign(n + 1, 0);
  for (const Pair& q : scratch_) ++offsets_[owner(q).i + 1];
  for (std::size_t i = 0; i < n; ++i) offsets_[i + 1] += offsets_[i];
  pairs_.resize(scratch_.size());
  fill_.assign(offsets_.begin(), offsets_.end() - 1);
  for (const Pair& q : scratch_) {
    const Pair o = owner(q);
    pairs_[fill_[o.i]++] = o;
  }
  rows_.clear();
  for (std::size_t i = 0; i < n; ++i)
    if (offsets_[i + 1] > offsets_[i]) rows_.push_back(std::uint32_t(i));
}

bool NeighborList::update(const Box& box, Particles& p, bool force) {
  const Vec3& L = box.lengths();
  motion_sum_ = have_pending_ ? motion_sum_ + pending_bound_ : INFINITY;
  have_pending_ = false;
  if (built_ && !force && skin_ > 0) {
    // Affine part: a pair at distance <= max_cut_ moves closer by at most max_cut_ (1 - L/L0).
    double shrink = 0.0;
    for (int k = 0; k < 3; ++k) shrink = std::max(shrink, 1.0 - L[k] / L0_[k]);
    const double budget = skin_ - max_cut_ * std::max(0.0, shrink);
    if (budget > 0 && 2.0 * motion_sum_ < budget) return false;  // no particle can have moved enough
    if (budget > 0) {
      const Vec3 s{L.x / L0_.x, L.y / L0_.y, L.z / L0_.z};
      const double lim2 = 0.25 * budget * budget;
      bool ok = true;
      const std::size_t n = p.size();
      // Plain differences: the list caches each pair's periodic image, so a position that a
      // caller wrapped since the build (a jump by L) must trigger a rebuild too.
      for (std::size_t i = 0; i < n; ++i) {
        if (norm2(p.position[i] - cmul(x0_[i], s)) > lim2) { ok = false; break; }
      }
      if (ok) return false;
    }
  }
  for (auto& x : p.position) x = box.wrap(x);
  det_->find_pairs(box, p.position, p.radius, skin_, scratch_);
  group_by_first(p.radius);
  images_.resize(pairs_.size());
  const Vec3 invL = box.inverse_lengths();
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const Vec3 d = p.position[pairs_[k].i] - p.position[pairs_[k].j];
    int code = 0, mult = 1;
    for (int a = 0; a < 3; ++a, mult *= 3) code += mult * (1 - int(std::nearbyint(d[a] * invL[a])));
    images_[k] = std::uint8_t(code);
  }
  x0_ = p.position;
  L0_ = L;
  max_cut_ = 2.0 * (p.size() ? *std::max_element(p.radius.begin(), p.radius.end()) : 0.0) + skin_;
  built_ = true;
  motion_sum_ = 0.0;
  ++rebuilds_;
  return true;
}

}  // namespace granmix
