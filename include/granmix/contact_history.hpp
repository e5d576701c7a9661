// The tangential springs of a frictional system (laws/tangential.hpp), one per touching pair,
// kept by the pair's particle ids so that they survive everything that renumbers pairs: Verlet
// list rebuilds, the near list's refreshes, the spatial re-sort of storage (which also changes
// which particle of a pair owns it), the box remap, snapshots and resume.
//
// Between list changes the springs are an array aligned with the near list (the force loop
// reads and writes springs()[k] for near pair k, no look-up). When the near list changed,
// align() carries every non-zero spring over to the pair with the same ids (a hash look-up per
// pair, once per list change). A spring is stored in the orientation of its pair in the list
// (the displacement of pair.i relative to pair.j); records() gives them with the smaller id
// first.
#pragma once
#include <cstdint>
#include <vector>

#include "granmix/neighbor_list.hpp"
#include "granmix/particles.hpp"
#include "granmix/vec3.hpp"

namespace granmix {

/// One contact's spring: particle ids i < j (input order) and xi, the tangential displacement
/// of i relative to j (m); the spring's force on i is -k_t xi.
struct ContactRecord {
  std::int64_t i = 0, j = 0;
  Vec3 xi;
  bool operator==(const ContactRecord&) const = default;
};

class ContactHistory {
 public:
  /// Re-aligns the springs with nl.near() when the list changed since the last call (its
  /// rebuild or refresh counters moved) or when records were set; otherwise does nothing.
  void align(const NeighborList& nl, const Particles& p);
  /// Springs aligned with nl.near().pairs (valid after align()).
  Vec3* springs() { return xi_.data(); }
  const Vec3* springs() const { return xi_.data(); }
  /// The non-zero springs, sorted by (i, j), with i < j.
  std::vector<ContactRecord> records() const;
  /// Replaces every spring (a snapshot's); applied by the next align(). Throws
  /// std::invalid_argument for a record with i >= j or a repeated pair.
  void set_records(const std::vector<ContactRecord>& r);
  std::size_t active() const;  ///< number of non-zero springs
  std::size_t size() const { return xi_.size(); }  ///< aligned pairs

 private:
  std::vector<Vec3> xi_;
  std::vector<std::uint64_t> key_;  // per aligned pair: (smaller id << 32) | larger id
  std::vector<std::uint8_t> flip_;  // per aligned pair: 1 when pair.i has the larger id
  std::vector<ContactRecord> pending_;
  bool have_pending_ = false;
  std::size_t rebuilds_ = std::size_t(-1), near_rebuilds_ = std::size_t(-1);
};

}  // namespace granmix
