#include "granmix/neighbor_list.hpp"

#include <algorithm>
#include <cmath>

#include "granmix/parallel_for.hpp"


namespace granmix {

NeighborList::NeighborList(std::unique_ptr<Detector> det, double skin, double near_fraction)
    : det_(std::move(det)), skin_(skin), near_fraction_(near_fraction) {}

namespace {
// Largest squared peculiar displacement |x_i - s x0_i|^2 (s = L/L0 componentwise): one pass
// without an early exit, four accumulators, so that it runs at memory speed.
// A maximum, so the threads (each over a contiguous part) give the serial result exactly.
double max_displacement2(const Particles& p, const std::vector<Vec3>& x0, const Vec3& s, int threads) {
  const Vec3* x = p.position.data();
  const Vec3* y = x0.data();
  const std::size_t n = p.size();
  return parallel_max(n, threads, [&](std::size_t a, std::size_t b) {
    double m[4] = {0, 0, 0, 0};
    std::size_t i = a;
    for (; i + 4 <= b; i += 4)
      for (int u = 0; u < 4; ++u) {
        const double dx = x[i + u].x - s.x * y[i + u].x, dy = x[i + u].y - s.y * y[i + u].y,
                     dz = x[i + u].z - s.z * y[i + u].z;
        m[u] = std::max(m[u], dx * dx + dy * dy + dz * dz);
      }
    for (; i < b; ++i) m[0] = std::max(m[0], norm2(x[i] - cmul(y[i], s)));
    return std::max(std::max(m[0], m[1]), std::max(m[2], m[3]));
  });
}

// True while no pair can have closed `skin` since positions x0 in a box of edges L0: twice the
// largest peculiar displacement plus the affine shrink of the longest cut-off below the skin.
// `motion` bounds the largest peculiar displacement since the build: the steppers' reported
// bounds (inf = unknown), or the displacement measured here, which then replaces it, so that
// the next full pass waits until the reported motion can have used up the rest of the budget.
bool list_still_valid(const Box& box, const Particles& p, double skin, const std::vector<Vec3>& x0, const Vec3& L0,
                      double max_cut, double& motion, std::size_t& checks, int threads) {
  const Vec3& L = box.lengths();
  // Affine part: a pair at distance <= max_cut moves closer by at most max_cut (1 - L/L0).
  double shrink = 0.0;
  for (int k = 0; k < 3; ++k) shrink = std::max(shrink, 1.0 - L[k] / L0[k]);
  const double budget = skin - max_cut * std::max(0.0, shrink);
  if (!(budget > 0)) return false;
  if (2.0 * motion < budget) return true;  // no particle can have moved enough
  // Plain differences: the list caches each pair's periodic image, so a position that a
  // caller wrapped since the build (a jump by L) must trigger a rebuild too.
  ++checks;
  const double d2 = max_displacement2(p, x0, Vec3{L.x / L0.x, L.y / L0.y, L.z / L0.z}, threads);
  motion = std::sqrt(d2);
  return d2 <= 0.25 * budget * budget;
}
}  // namespace

void NeighborList::build_near(const Box& box, const Particles& p) {
  // the pairs of the outer list closer than r_i + r_j + near skin, in the same rows
  const std::size_t n = p.size();
  const double s_in = near_skin();
  Vec3 shift[27];
  for (int c = 0; c < 27; ++c) shift[c] = image_shift(c, box.lengths());
  npairs_.clear();
  nimages_.clear();
  nrows_.clear();
  noffsets_.assign(n + 1, 0);
  const Vec3* x = p.position.data();
  const double* r = p.radius.data();
  const int threads = threads_;
  if (threads > 1) {
    // threaded: mark the near pairs row by row, count them per row, then copy them in order;
    // the same list as the serial loop below (which keeps its single pass)
    near_flag_.resize(pairs_.size());
    std::uint8_t* flag = near_flag_.data();
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t c = 0;
      for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
        const std::uint32_t j = pairs_[k].j;
        const double cut = r[i] + r[j] + s_in;
        flag[k] = norm2(x[i] - x[j] + shift[images_[k]]) < cut * cut;
        c += flag[k];
      }
      noffsets_[i + 1] = c;
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (noffsets_[i + 1]) nrows_.push_back(std::uint32_t(i));
      noffsets_[i + 1] += noffsets_[i];
    }
    npairs_.resize(noffsets_[n]);
    nimages_.resize(noffsets_[n]);
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t q = noffsets_[i];
      for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k)
        if (flag[k]) npairs_[q] = pairs_[k], nimages_[q] = images_[k], ++q;
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      noffsets_[i] = std::uint32_t(npairs_.size());
      for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
        const std::uint32_t j = pairs_[k].j;
        const double cut = r[i] + r[j] + s_in;
        if (norm2(x[i] - x[j] + shift[images_[k]]) < cut * cut) {
          npairs_.push_back(pairs_[k]);
          nimages_.push_back(images_[k]);
        }
      }
      if (npairs_.size() > noffsets_[i]) nrows_.push_back(std::uint32_t(i));
    }
  }
  noffsets_[n] = std::uint32_t(npairs_.size());
  xn0_ = p.position;
  Ln0_ = box.lengths();
  nmax_cut_ = max_cut_ - skin_ + s_in;
  nmotion_sum_ = 0.0;
  ++near_rebuilds_;
}

NeighborList::View NeighborList::near() const {
  if (!near_enabled()) return {pairs_, images_, offsets_, rows_};
  return {npairs_, nimages_, noffsets_, nrows_};
}

std::size_t NeighborList::memory_bytes() const {
  return (pairs_.capacity() + scratch_.capacity() + npairs_.capacity()) * sizeof(Pair) + images_.capacity() +
         nimages_.capacity() +
         (offsets_.capacity() + fill_.capacity() + rows_.capacity() + noffsets_.capacity() + nrows_.capacity()) *
             sizeof(std::uint32_t) +
         (x0_.capacity() + xn0_.capacity()) * sizeof(Vec3) + det_->memory_bytes();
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
  const double bound = have_pending_ ? pending_bound_ : INFINITY;
  // a peculiar displacement grows with the box's expansion since the previous update
  double grow = 1.0;
  for (int k = 0; k < 3; ++k) grow = std::max(grow, L[k] / Lprev_[k]);
  Lprev_ = L;
  motion_sum_ = motion_sum_ * grow + bound;
  nmotion_sum_ = nmotion_sum_ * grow + bound;
  have_pending_ = false;
  if (built_ && !force && skin_ > 0 && list_still_valid(box, p, skin_, x0_, L0_, max_cut_, motion_sum_, displacement_checks_, threads_)) {
    // the outer list holds every pair that can touch; refresh the near list when it may not
    if (near_enabled() && !list_still_valid(box, p, near_skin(), xn0_, Ln0_, nmax_cut_, nmotion_sum_, displacement_checks_, threads_))
      build_near(box, p);
    return false;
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
  Lprev_ = L;
  max_cut_ = 2.0 * (p.size() ? *std::max_element(p.radius.begin(), p.radius.end()) : 0.0) + skin_;
  built_ = true;
  motion_sum_ = 0.0;
  ++rebuilds_;
  if (near_enabled()) build_near(box, p);
  return true;
}

}  // namespace granmix
