// The force loop's kernels, shared by the serial loop (system.cpp) and the threaded one
// (force_blocks.cpp): the pair geometry and the contact law (contact_law.hpp) on it, and the
// accumulation of a pair's force into a particle's. Both loops call exactly these functions,
// so that a pair's force and every addition to a particle's force round alike in both.
#pragma once
#include <cmath>
#include <cstdint>

#include "granmix/contact_law.hpp"
#include "granmix/neighbor_list.hpp"
#include "granmix/particles.hpp"
#include "granmix/vec3.hpp"

namespace granmix::detail {

// One pair: fn is the normal force (N), s = fn / dist the factor of the separation d in the force
// on i (F = s d), dist the centre distance, delta the overlap.
struct PairForce {
  double fn, s, dist, delta;
};

// What the law reads of the pair besides the overlap: nothing is loaded for a law that reads
// nothing (Law::reads_pair_data), so the linear law's loop touches only positions, velocities
// and radii.
template <class Law>
inline PairData pair_data(const Law&, double ri, double rj, const double* im, std::uint32_t i, std::uint32_t j) {
  if constexpr (Law::reads_pair_data) return PairData{ri, rj, im[i], im[j]};
  else return PairData{0, 0, 0, 0};
}

// Returns false if the pair does not touch.
template <class Law>
inline bool pair_force(const Vec3& d, const Vec3& vrel, double cut, const Law& law, const PairData& pd, PairForce& o) {
  const double r2 = norm2(d);
  if (r2 >= cut * cut) return false;
  o.dist = std::sqrt(r2);
  const double inv = 1.0 / o.dist;
  o.delta = cut - o.dist;
  // overlap rate d(delta)/dt = -(v_rel . d) / |d|
  o.fn = law.normal_force(o.delta, dot(vrel, d), inv, pd);
  o.s = o.fn * inv;
  return true;
}

// o += s d and o -= s d with one rounding per component, for the threaded loop: a fused
// multiply-add where the CPU has one, which is what GCC's contraction makes of the serial loop's
// `fi += F; f[j] -= F` (F = s d), plain otherwise. Left to the contraction, the threaded loop was
// rounded differently (tests/core/test_threads.cpp); the serial loop keeps its own spelling,
// which GCC vectorises (written with these, it ran 10-20% slower).
inline void add_scaled(Vec3& o, double s, const Vec3& d) {
#ifdef __FMA__
  o.x = std::fma(s, d.x, o.x), o.y = std::fma(s, d.y, o.y), o.z = std::fma(s, d.z, o.z);
#else
  o.x += s * d.x, o.y += s * d.y, o.z += s * d.z;
#endif
}
inline void sub_scaled(Vec3& o, double s, const Vec3& d) {
#ifdef __FMA__
  o.x = std::fma(-s, d.x, o.x), o.y = std::fma(-s, d.y, o.y), o.z = std::fma(-s, d.z, o.z);
#else
  o.x -= s * d.x, o.y -= s * d.y, o.z -= s * d.z;
#endif
}

// Large systems (particle data far beyond the caches) prefetch the data of the pair this many
// places ahead in the list: the loads of x_j, v_j, r_j and f_j then overlap the force arithmetic
// instead of stalling it. Small systems skip it (SystemOptions::prefetch_min_particles).
constexpr std::size_t kPrefetchAhead = 32;

// The force loop walks the list row by row (the owner's force in registers) once rows average
// this many pairs, else pair by pair (measured on W1/W2, docs/performance.md); the serial and
// the threaded loop choose alike.
constexpr double kRowLoopMinPairsPerRow = 4.0;
inline bool row_traversal(const NeighborList::View& list) {
  return double(list.pairs.size()) >= kRowLoopMinPairsPerRow * double(list.rows.size());
}

}  // namespace granmix::detail
