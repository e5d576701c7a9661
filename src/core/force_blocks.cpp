#include "core/force_blocks.hpp"

#include <omp.h>

#include <algorithm>

#include "core/pair_loop.hpp"

namespace granmix::detail {

void ForceBlocks::plan(const NeighborList& nl, std::size_t n, int threads) {
  const NeighborList::View list = nl.near();
  if (key_rebuilds_ == nl.rebuilds() && key_near_ == nl.near_rebuilds() && key_n_ == n && key_threads_ == threads &&
      key_pairs_ == list.pairs.data())
    return;
  key_rebuilds_ = nl.rebuilds(), key_near_ = nl.near_rebuilds(), key_n_ = n, key_threads_ = threads;
  key_pairs_ = list.pairs.data();
  const std::uint32_t* off = list.offsets.data();
  const std::size_t np = list.pairs.size();
  const int nb = std::max(1, threads);
  // block boundaries at the particles where the pair count passes b np / nb
  first_.assign(std::size_t(nb) + 1, 0);
  first_[nb] = std::uint32_t(n);
  for (int b = 1; b < nb; ++b) {
    const std::size_t target = np * std::size_t(b) / std::size_t(nb);
    first_[b] = std::uint32_t(std::lower_bound(off, off + n + 1, std::uint32_t(target)) - off);
    first_[b] = std::clamp(first_[b], first_[b - 1], std::uint32_t(n));
  }
  row_first_.resize(first_.size());
  for (std::size_t b = 0; b < first_.size(); ++b)
    row_first_[b] = std::uint32_t(std::lower_bound(list.rows.begin(), list.rows.end(), first_[b]) - list.rows.begin());
  auto block_of = [&](std::uint32_t i) {
    return int(std::upper_bound(first_.begin(), first_.end(), i) - first_.begin()) - 1;
  };
  halo_.clear();
  std::vector<int> target_block;
  for (int b = 0; b < nb; ++b) {
    const std::uint32_t lo = first_[b], hi = first_[b + 1];
    for (std::uint32_t k = off[lo]; k < off[hi]; ++k) {
      const std::uint32_t j = list.pairs[k].j;
      if (j < lo || j >= hi) {
        halo_.push_back(k);
        target_block.push_back(block_of(j));
      }
    }
  }
  // the incoming halo entries of each block, split by the side they come from; ascending in
  // the entry index = in pair order = in the serial loop's order
  below_first_.assign(std::size_t(nb) + 1, 0);
  above_first_.assign(std::size_t(nb) + 1, 0);
  for (std::size_t h = 0; h < halo_.size(); ++h) {
    const int tb = target_block[h];
    const bool from_below = list.pairs[halo_[h]].i < first_[tb];
    ++(from_below ? below_first_ : above_first_)[std::size_t(tb) + 1];
  }
  for (int b = 0; b < nb; ++b) {
    below_first_[b + 1] += below_first_[b];
    above_first_[b + 1] += above_first_[b];
  }
  below_.resize(below_first_[nb]);
  above_.resize(above_first_[nb]);
  std::vector<std::uint32_t> fb(below_first_.begin(), below_first_.end() - 1), fa(above_first_.begin(), above_first_.end() - 1);
  for (std::size_t h = 0; h < halo_.size(); ++h) {
    const int tb = target_block[h];
    if (list.pairs[halo_[h]].i < first_[tb]) below_[fb[tb]++] = std::uint32_t(h);
    else above_[fa[tb]++] = std::uint32_t(h);
  }
  term_.resize(halo_.size());
}

namespace {

// The serial loop of system.cpp (pair_loop, kForces without kStats) over one block's rows,
// except that a contribution to a particle outside [lo, hi) is left to that particle's block.
// The law, the image shifts and the strain rate are copied in (by value, into locals): through
// a pointer or a reference the compiler would have to reload them after every store to f.
template <bool kRows, bool kPrefetch, class Law>
void block_loop(const NeighborList::View& list, const Particles& p, const Vec3* v, const Vec3* shift_in,
                const Vec3 rate, const Law law, Vec3* f, std::uint32_t lo, std::uint32_t hi, std::uint32_t r0,
                std::uint32_t r1) {
  Vec3 shift[27];
  for (int c = 0; c < 27; ++c) shift[c] = shift_in[c];
  const Vec3* x = p.position.data();
  const double* r = p.radius.data();
  const double* im = p.inv_mass.data();
  const Pair* pairs = list.pairs.data();
  const std::uint8_t* img = list.images.data();
  const std::uint32_t* off = list.offsets.data();
  const std::size_t np = list.pairs.size();
  PairForce pf;
  auto prefetch_j = [&](std::uint32_t j) {
    __builtin_prefetch(&x[j]);
    __builtin_prefetch(&v[j]);
    __builtin_prefetch(&r[j]);
    __builtin_prefetch(&f[j], 1);
  };
  if constexpr (kRows) {
    for (std::uint32_t q = r0; q < r1; ++q) {
      const std::uint32_t i = list.rows[q];
      const std::uint32_t k0 = off[i], k1 = off[i + 1];
      const Vec3 xi = x[i], vi = v[i];
      const double ri = r[i];
      Vec3 fi{0, 0, 0};
      for (std::uint32_t k = k0; k < k1; ++k) {
        if (kPrefetch && k + kPrefetchAhead < np) prefetch_j(pairs[k + kPrefetchAhead].j);
        const std::uint32_t j = pairs[k].j;
        const Vec3 d = xi - x[j] + shift[img[k]];
        if (!pair_force(d, vi - v[j] + cmul(rate, d), ri + r[j], law, pair_data(law, ri, r[j], im, i, j), pf)) continue;
        add_scaled(fi, pf.s, d);
        if (j >= lo && j < hi) sub_scaled(f[j], pf.s, d);
      }
      f[i] += fi;
    }
  } else {
    for (std::size_t k = off[lo]; k < off[hi]; ++k) {
      if (kPrefetch && k + kPrefetchAhead < np) {
        __builtin_prefetch(&x[pairs[k + kPrefetchAhead].i]);
        prefetch_j(pairs[k + kPrefetchAhead].j);
      }
      const std::uint32_t i = pairs[k].i, j = pairs[k].j;
      const Vec3 d = x[i] - x[j] + shift[img[k]];
      if (!pair_force(d, v[i] - v[j] + cmul(rate, d), r[i] + r[j], law, pair_data(law, r[i], r[j], im, i, j), pf)) continue;
      add_scaled(f[i], pf.s, d);
      if (j >= lo && j < hi) sub_scaled(f[j], pf.s, d);
    }
  }
}

inline void apply(const std::vector<ForceBlocks::Term>& term, const std::uint32_t* idx, std::uint32_t a,
                  std::uint32_t b, Vec3* f) {
  for (std::uint32_t q = a; q < b; ++q) {
    const ForceBlocks::Term& t = term[idx[q]];
    if (t.touch) sub_scaled(f[t.j], t.s, t.d);
  }
}

}  // namespace

void ForceBlocks::add_forces(const NeighborList& nl, const Particles& p, const Vec3* v, const Box& box,
                             const ContactLaw& law, Vec3* f, bool prefetch) {
  const NeighborList::View list = nl.near();
  const bool rows = row_traversal(list);  // the serial loop's choice
  Vec3 shift[27];
  for (int c = 0; c < 27; ++c) shift[c] = NeighborList::image_shift(c, box.lengths());
  const Vec3 rate = box.strain_rate();
  const int nb = blocks();
  const std::size_t nh = halo_.size();
  std::visit(
      [&](const auto& l) {
        const Vec3* x = p.position.data();
        const double* r = p.radius.data();
        const double* im = p.inv_mass.data();
        const Pair* pairs = list.pairs.data();
        const std::uint8_t* img = list.images.data();
#pragma omp parallel num_threads(nb)
        {
          // the halo pairs' contributions to their second particle
#pragma omp for schedule(static)
          for (std::size_t h = 0; h < nh; ++h) {
            const std::uint32_t k = halo_[h];
            const std::uint32_t i = pairs[k].i, j = pairs[k].j;
            Term& t = term_[h];
            t.j = j;
            t.d = x[i] - x[j] + shift[img[k]];
            PairForce pf;
            t.touch = pair_force(t.d, v[i] - v[j] + cmul(rate, t.d), r[i] + r[j], l, pair_data(l, r[i], r[j], im, i, j), pf);
            t.s = t.touch ? pf.s : 0.0;
          }
          // each block: what comes from blocks before it, its own rows, what comes from after
#pragma omp for schedule(static, 1)
          for (int b = 0; b < nb; ++b) {
            apply(term_, below_.data(), below_first_[b], below_first_[b + 1], f);
            const std::uint32_t lo = first_[b], hi = first_[b + 1], r0 = row_first_[b], r1 = row_first_[b + 1];
            if (rows) {
              if (prefetch) block_loop<true, true>(list, p, v, shift, rate, l, f, lo, hi, r0, r1);
              else block_loop<true, false>(list, p, v, shift, rate, l, f, lo, hi, r0, r1);
            } else {
              if (prefetch) block_loop<false, true>(list, p, v, shift, rate, l, f, lo, hi, r0, r1);
              else block_loop<false, false>(list, p, v, shift, rate, l, f, lo, hi, r0, r1);
            }
            apply(term_, above_.data(), above_first_[b], above_first_[b + 1], f);
          }
        }
      },
      law);
}

}  // namespace granmix::detail
