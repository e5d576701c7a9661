// Clearance queries on periodic linked cells (cell_grid.hpp).
#include "pores/cell_grid.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace granmix::pores_detail {

ClearanceGrid::ClearanceGrid(const Box& box, const std::vector<Vec3>& x, const std::vector<double>& r)
    : box_(box), x_(x), r_(r) {
  for (double v : r) r_max_ = std::max(r_max_, v);
  const double spacing = std::cbrt(box.volume() / double(x.size()));
  for (int d = 0; d < 3; ++d) {
    n_[d] = std::max(1, std::min(256, int(box.lengths()[d] / std::max(spacing, 1e-300))));
    h_[d] = box.lengths()[d] / n_[d];
  }
  // Counting sort of the particles by cell.
  start_.assign(std::size_t(n_[0]) * n_[1] * n_[2] + 1, 0);
  std::vector<std::uint32_t> cell(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) ++start_[(cell[i] = index(x[i])) + 1];
  for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
  items_.resize(x.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < x.size(); ++i) items_[fill[cell[i]]++] = std::uint32_t(i);
  stamp_.assign(start_.size() - 1, 0);
}

std::uint32_t ClearanceGrid::index(const Vec3& p) const {
  int k[3];
  for (int d = 0; d < 3; ++d) k[d] = std::min(n_[d] - 1, std::max(0, int(p[d] / h_[d])));
  return std::uint32_t(flat(k[0], k[1], k[2]));
}

double ClearanceGrid::clearance(const Vec3& z0, double limit) const {
  const Vec3 z = box_.wrap(z0);
  int c0[3];
  for (int d = 0; d < 3; ++d) c0[d] = std::min(n_[d] - 1, std::max(0, int(z[d] / h_[d])));
  const int m_all = std::max({n_[0], n_[1], n_[2]}) / 2 + 1;  // rings cover every cell
  const double h_min = std::min({h_[0], h_[1], h_[2]});
  double best = limit;
  auto visit = [&](std::size_t cell) {
    for (std::uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) {
      const std::uint32_t i = items_[k];
      const double far = best + r_[i];
      if (far <= 0) continue;  // d - r_i >= -r_i >= best: cannot improve
      const Vec3 d = box_.minimum_image_wrapped(x_[i] - z);
      const double d2 = norm2(d);
      if (d2 < far * far) best = std::min(best, std::sqrt(d2) - r_[i]);
    }
  };
  ++epoch_;
  for (int m = 0; m <= m_all; ++m) {
    // Every unvisited cell is at Chebyshev offset >= m from z's cell, hence every particle
    // in it at least (m - 1) h_min away.
    if (m > 0 && (m - 1) * h_min >= best + r_max_) break;
    for (int a = -m; a <= m; ++a)
      for (int b = -m; b <= m; ++b)
        for (int c = -m; c <= m; ++c) {
          if (std::max({std::abs(a), std::abs(b), std::abs(c)}) != m) continue;
          const std::size_t cell = flat(wrap(c0[0] + a, 0), wrap(c0[1] + b, 1), wrap(c0[2] + c, 2));
          if (stamp_[cell] == epoch_) continue;  // a wrapped ring reaches a cell twice
          stamp_[cell] = epoch_;
          visit(cell);
        }
  }
  return best;
}

}  // namespace granmix::pores_detail
