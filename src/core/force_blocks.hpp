// The threaded force loop. Its result is the serial loop's, to the last bit, for every thread
// count (docs/performance.md, "Threads").
//
// A particle's force is a sum, and floating-point sums depend on their order; the serial loop
// (system.cpp) adds each pair's force to both particles in the order of the pair list. The
// threaded loop keeps that order for every particle. The particles are cut into as many blocks
// of consecutive storage index as there are threads (storage is spatially sorted, so a block is
// roughly a slab of the box), balanced by pairs, and each thread runs the serial loop over the
// rows of its block. A pair whose second particle j lies in another block (a halo pair) would
// race; its contribution to j is instead computed beforehand, in a parallel pass, and added by
// j's own thread, at j's place in the serial order: contributions from blocks before j's
// block before j's block's own work, those from blocks after it after. The pair's force on its
// owner is computed again in the block loop, by the same kernel (pair_loop.hpp), so it rounds
// alike. Halo pairs are those crossing a block boundary: a few percent of the pairs.
#pragma once
#include <cstdint>
#include <vector>

#include "granmix/box.hpp"
#include "granmix/contact_law.hpp"
#include "granmix/neighbor_list.hpp"
#include "granmix/particles.hpp"
#include "granmix/vec3.hpp"

namespace granmix::detail {

class ForceBlocks {
 public:
  /// Rebuilds the blocks when the list changed (rebuild counters) or the thread count did.
  void plan(const NeighborList& nl, std::size_t n, int threads);
  /// Adds the contact forces, as the serial loop would (no statistics).
  void add_forces(const NeighborList& nl, const Particles& p, const Vec3* v, const Box& box,
                  const ContactLaw& law, Vec3* f, bool prefetch);
  int blocks() const { return int(first_.size()) - 1; }
  std::size_t halo_pairs() const { return halo_.size(); }

  /// A halo pair's contribution to its second particle j: F_j = -s d (if the pair touches).
  struct Term {
    Vec3 d;
    double s;
    std::uint32_t j;
    bool touch;
  };

 private:
  std::size_t key_rebuilds_ = ~std::size_t(0), key_near_ = ~std::size_t(0), key_n_ = 0;
  int key_threads_ = 0;
  const void* key_pairs_ = nullptr;
  std::vector<std::uint32_t> first_;      // block b holds particles [first_[b], first_[b+1])
  std::vector<std::uint32_t> row_first_;  // and rows [row_first_[b], row_first_[b+1]) of the list
  std::vector<std::uint32_t> halo_;       // pair index k of every halo pair, ascending
  // per block: the halo entries (indices into halo_) whose j lies in it, from blocks before
  // (below) and after (above) it, each ascending
  std::vector<std::uint32_t> below_, below_first_, above_, above_first_;
  std::vector<Term> term_;
};

}  // namespace granmix::detail
