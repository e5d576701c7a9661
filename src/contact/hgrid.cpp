// Hierarchical grid (Ogarko & Luding 2012; Krijgsman, Ogarko & Luding 2014).
//
// Particles are split into size classes ("levels"); each level has its own periodic cell grid
// whose edge is at least the level's largest contact cut-off 2 r_max + skin. A pair inside one
// level is found by a half stencil of neighbour cells (13 + own cell). A pair across levels is
// found from one side only: either the particle of the finer level searches the few cells of
// every coarser level that its reach overlaps (finer-to-coarser, the default), or the coarse
// particle searches every finer level (coarser-to-finer). The cost per particle is then set by
// its own level's occupancy, not by the size ratio.
//
// The single-level linked-cell detector is the same structure with one level.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "granmix/detector.hpp"

namespace granmix {
namespace {

struct Level {
  double rmax = 0.0;  // largest radius on this level (m)
  int n[3] = {1, 1, 1};
  double scale[3] = {1, 1, 1};  // cells per metre along each axis
  std::vector<std::uint32_t> members;   // particle indices (input order)
  std::vector<std::uint32_t> start;     // cell -> first slot, size ncells + 1
  std::vector<std::uint32_t> occupied;  // cells holding at least one particle
  std::vector<std::uint32_t> idx;       // slot -> particle index
  std::vector<Vec3> pos;                // slot -> wrapped position
  std::vector<double> rad;              // slot -> radius

  std::size_t ncells() const { return std::size_t(n[0]) * n[1] * n[2]; }
  std::uint32_t cell(int cx, int cy, int cz) const {
    return std::uint32_t((std::size_t(cz) * n[1] + cy) * n[0] + cx);
  }
  int coord(double x, int k) const {
    int c = static_cast<int>(x * scale[k]);
    return c >= n[k] ? n[k] - 1 : (c < 0 ? 0 : c);
  }
  bool all_three_or_more() const { return n[0] >= 3 && n[1] >= 3 && n[2] >= 3; }

  void build(const Box& box, std::span<const Vec3> x, std::span<const double> r, double skin) {
    const Vec3& L = box.lengths();
    const double cut = (2.0 * rmax + skin) * (1.0 + 1e-9);
    std::size_t total = 1;
    for (int k = 0; k < 3; ++k) {
      n[k] = std::max(1, static_cast<int>(std::floor(L[k] / cut)));
      total *= std::size_t(n[k]);
    }
    // A sparse level (few particles in a large box) would get far more cells than particles:
    // coarsen it (any cell edge >= cut is correct) so memory stays O(N).
    const std::size_t cap = std::max<std::size_t>(64, 4 * members.size());
    if (total > cap) {
      const double f = std::cbrt(double(total) / double(cap));
      total = 1;
      for (int k = 0; k < 3; ++k) {
        n[k] = std::max(1, static_cast<int>(std::floor(n[k] / f)));
        total *= std::size_t(n[k]);
      }
    }
    for (int k = 0; k < 3; ++k) scale[k] = n[k] / L[k];
    start.assign(total + 1, 0);
    const std::size_t m = members.size();
    std::vector<std::uint32_t> cell_of(m);
    for (std::size_t a = 0; a < m; ++a) {
      const Vec3 p = box.wrap(x[members[a]]);
      cell_of[a] = cell(coord(p.x, 0), coord(p.y, 1), coord(p.z, 2));
      ++start[cell_of[a] + 1];
    }
    occupied.clear();
    for (std::size_t c = 0; c < total; ++c) {
      if (start[c + 1] > 0) occupied.push_back(std::uint32_t(c));
      start[c + 1] += start[c];
    }
    idx.resize(m);
    pos.resize(m);
    rad.resize(m);
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t a = 0; a < m; ++a) {
      const std::uint32_t s = fill[cell_of[a]]++;
      const std::uint32_t i = members[a];
      idx[s] = i;
      pos[s] = box.wrap(x[i]);
      rad[s] = r[i];
    }
  }
};

class HGrid final : public Detector {
 public:
  HGrid(HGridOptions opt, bool single_level) : opt_(opt), single_(single_level) {}
  std::string name() const override {
    if (single_) return "cells";
    return opt_.cross_level == HGridOptions::CrossLevel::kFinerToCoarser ? "hgrid" : "hgrid-topdown";
  }

  std::size_t memory_bytes() const override {
    std::size_t b = 0;
    for (const auto& l : levels_)
      b += (l.members.capacity() + l.start.capacity() + l.occupied.capacity() + l.idx.capacity()) * 4 +
           l.pos.capacity() * sizeof(Vec3) + l.rad.capacity() * 8;
    return b;
  }

  void find_pairs(const Box& box, std::span<const Vec3> x, std::span<const double> r, double skin,
                  std::vector<Pair>& out) override {
    out.clear();
    if (x.empty()) return;
    if (x.size() != r.size()) throw std::invalid_argument("detector: position and radius lengths differ");
    if (x.size() >= std::numeric_limits<std::uint32_t>::max())
      throw std::invalid_argument("detector: too many particles for 32-bit indices");
    classify(r);
    check_minimum_image(box, levels_.front().rmax, skin);
    for (auto& l : levels_) l.build(box, x, r, skin);
    for (auto& l : levels_) own_level(box, l, skin, out);
    const std::size_t nl = levels_.size();
    for (std::size_t a = 0; a < nl; ++a)
      for (std::size_t b = 0; b < nl; ++b) {
        // levels_ is ordered coarse (0) to fine.
        const bool fine_to_coarse = opt_.cross_level == HGridOptions::CrossLevel::kFinerToCoarser;
        if (fine_to_coarse ? (b < a) : (b > a)) cross_level(box, levels_[a], levels_[b], skin, out);
      }
  }

 private:
  // Groups particles into levels: level 0 holds the largest radii; a radius joins the current
  // level while r_max_level / r <= max_level_ratio.
  void classify(std::span<const double> r) {
    // distinct radii, descending: one O(N) pass while there are few (the paper's bidisperse
    // mixtures have two), a sort of all radii only for polydisperse packings
    std::vector<double>& sorted = distinct_;
    sorted.clear();
    constexpr std::size_t kFew = 16;
    for (double v : r) {
      if (std::find(sorted.begin(), sorted.end(), v) != sorted.end()) continue;
      sorted.push_back(v);
      if (sorted.size() > kFew) break;
    }
    if (sorted.size() > kFew) sorted.assign(r.begin(), r.end());
    std::sort(sorted.begin(), sorted.end(), std::greater<>());
    sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
    if (!(sorted.back() > 0) || !std::isfinite(sorted.front()))
      throw std::invalid_argument("detector: radii must be finite and > 0");
    std::vector<double> tops;  // r_max of each level, descending
    for (double v : sorted)
      if (single_ ? tops.empty() : (tops.empty() || tops.back() / v > opt_.max_level_ratio)) tops.push_back(v);
    levels_.resize(tops.size());
    for (std::size_t l = 0; l < tops.size(); ++l) {
      levels_[l].rmax = tops[l];
      levels_[l].members.clear();
    }
    for (std::size_t i = 0; i < r.size(); ++i) {
      // first level whose lower bound (next level's top) is below r
      std::size_t l = 0;
      while (l + 1 < tops.size() && r[i] <= tops[l + 1]) ++l;
      levels_[l].members.push_back(std::uint32_t(i));
    }
  }

  static void own_level(const Box& box, const Level& l, double skin, std::vector<Pair>& out) {
    const Vec3& L = box.lengths();
    if (l.all_three_or_more()) {
      static constexpr int kHalf[13][3] = {{1, 0, 0},  {-1, 1, 0}, {0, 1, 0},  {1, 1, 0},  {-1, -1, 1},
                                           {0, -1, 1}, {1, -1, 1}, {-1, 0, 1}, {0, 0, 1},  {1, 0, 1},
                                           {-1, 1, 1}, {0, 1, 1},  {1, 1, 1}};
      for (std::uint32_t c : l.occupied) {
        const int cx = int(c % l.n[0]), cy = int((c / l.n[0]) % l.n[1]), cz = int(c / (std::size_t(l.n[0]) * l.n[1]));
        const std::uint32_t b0 = l.start[c], b1 = l.start[c + 1];
        for (std::uint32_t a = b0; a < b1; ++a)
          for (std::uint32_t b = a + 1; b < b1; ++b) test(l, a, l, b, l.pos[a] - l.pos[b], skin, out);
        for (const auto& o : kHalf) {
          int q[3] = {cx + o[0], cy + o[1], cz + o[2]};
          Vec3 shift{0, 0, 0};
          for (int k = 0; k < 3; ++k) {
            if (q[k] >= l.n[k]) { q[k] -= l.n[k]; shift[k] = L[k]; }
            else if (q[k] < 0) { q[k] += l.n[k]; shift[k] = -L[k]; }
          }
          const std::uint32_t c2 = l.cell(q[0], q[1], q[2]);
          const std::uint32_t e0 = l.start[c2], e1 = l.start[c2 + 1];
          if (e0 == e1) continue;
          for (std::uint32_t a = b0; a < b1; ++a) {
            const Vec3 pa = l.pos[a] - shift;
            for (std::uint32_t b = e0; b < e1; ++b) test(l, a, l, b, pa - l.pos[b], skin, out);
          }
        }
      }
      return;
    }
    // Fewer than three cells along some axis: neighbour offsets wrap onto the same cell, so
    // take the distinct neighbour cells and the minimum image.
    std::vector<std::uint32_t> nb;
    for (std::uint32_t c : l.occupied) {
      const int cx = int(c % l.n[0]), cy = int((c / l.n[0]) % l.n[1]), cz = int(c / (std::size_t(l.n[0]) * l.n[1]));
      nb.clear();
      for (int oz = -1; oz <= 1; ++oz)
        for (int oy = -1; oy <= 1; ++oy)
          for (int ox = -1; ox <= 1; ++ox) {
            const int q[3] = {(cx + ox + l.n[0]) % l.n[0], (cy + oy + l.n[1]) % l.n[1], (cz + oz + l.n[2]) % l.n[2]};
            const std::uint32_t c2 = l.cell(q[0], q[1], q[2]);
            if (c2 >= c) nb.push_back(c2);
          }
      std::sort(nb.begin(), nb.end());
      nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
      const std::uint32_t b0 = l.start[c], b1 = l.start[c + 1];
      for (std::uint32_t c2 : nb) {
        const std::uint32_t e0 = l.start[c2], e1 = l.start[c2 + 1];
        for (std::uint32_t a = b0; a < b1; ++a)
          for (std::uint32_t b = (c2 == c ? a + 1 : e0); b < e1; ++b)
            test(l, a, l, b, box.minimum_image(l.pos[a] - l.pos[b]), skin, out);
      }
    }
  }

  // Every particle of level `from` searches the cells of level `to` that its reach overlaps.
  static void cross_level(const Box& box, const Level& from, const Level& to, double skin,
                          std::vector<Pair>& out) {
    if (from.idx.empty() || to.idx.empty()) return;
    const Vec3& L = box.lengths();
    for (std::size_t a = 0; a < from.idx.size(); ++a) {
      const Vec3 p = from.pos[a];
      const double reach = from.rad[a] + to.rmax + skin;
      int lo[3], hi[3];
      bool full = false;
      for (int k = 0; k < 3; ++k) {
        lo[k] = static_cast<int>(std::floor((p[k] - reach) * to.scale[k]));
        hi[k] = static_cast<int>(std::floor((p[k] + reach) * to.scale[k]));
        if (hi[k] - lo[k] + 1 >= to.n[k]) { lo[k] = 0; hi[k] = to.n[k] - 1; full = true; }
      }
      for (int qz = lo[2]; qz <= hi[2]; ++qz) {
        const int wz = ((qz % to.n[2]) + to.n[2]) % to.n[2];
        const double sz = L.z * double((qz - wz) / to.n[2]);
        for (int qy = lo[1]; qy <= hi[1]; ++qy) {
          const int wy = ((qy % to.n[1]) + to.n[1]) % to.n[1];
          const double sy = L.y * double((qy - wy) / to.n[1]);
          for (int qx = lo[0]; qx <= hi[0]; ++qx) {
            const int wx = ((qx % to.n[0]) + to.n[0]) % to.n[0];
            const double sx = L.x * double((qx - wx) / to.n[0]);
            const std::uint32_t c2 = to.cell(wx, wy, wz);
            const std::uint32_t e0 = to.start[c2], e1 = to.start[c2 + 1];
            const Vec3 pa = p - Vec3{sx, sy, sz};
            for (std::uint32_t b = e0; b < e1; ++b) {
              const Vec3 d = full ? box.minimum_image(p - to.pos[b]) : pa - to.pos[b];
              test(from, std::uint32_t(a), to, b, d, skin, out);
            }
          }
        }
      }
    }
  }

  static inline void test(const Level& la, std::uint32_t a, const Level& lb, std::uint32_t b, const Vec3& d,
                          double skin, std::vector<Pair>& out) {
    const double cut = la.rad[a] + lb.rad[b] + skin;
    if (norm2(d) < cut * cut) out.push_back({la.idx[a], lb.idx[b]});
  }

  HGridOptions opt_;
  bool single_;
  std::vector<Level> levels_;
  std::vector<double> distinct_;  // scratch of classify()
};

}  // namespace

std::unique_ptr<Detector> make_hgrid_detector(HGridOptions opt) { return std::make_unique<HGrid>(opt, false); }
std::unique_ptr<Detector> make_cell_detector() { return std::make_unique<HGrid>(HGridOptions{}, true); }

}  // namespace granmix
