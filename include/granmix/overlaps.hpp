// The overlapping pairs of a System's neighbour list, for the static measurements that need
// them outside the force loop (force balance, pressure by contact type, FIRE's mean contact
// force). One loop, so the overlap and the branch vector are computed the same way everywhere.
#pragma once
#include <cmath>

#include "granmix/system.hpp"

namespace granmix {

/// One overlapping pair: d = minimum image of x_i - x_j, l = |d|, overlap = r_i + r_j - l > 0,
/// r_eff = r_i r_j / (r_i + r_j) (what a contact law's elastic part reads).
struct Overlap {
  std::uint32_t i, j;
  Vec3 d;
  double l;
  double overlap;
  double r_eff;
};

/// Calls f(const Overlap&) for every pair of sys's neighbour list whose spheres overlap, in the
/// list's order. Does not update the list: call sys.neighbor_list().update(...) first where
/// positions moved since the last force evaluation.
template <class F>
void for_each_overlap(System& sys, F&& f) {
  const auto& p = sys.particles;
  for (const Pair& pr : sys.neighbor_list().pairs()) {
    const Vec3 d = sys.box.minimum_image(p.position[pr.i] - p.position[pr.j]);
    const double cut = p.radius[pr.i] + p.radius[pr.j];
    const double r2 = norm2(d);
    if (r2 >= cut * cut) continue;
    const double l = std::sqrt(r2);
    f(Overlap{pr.i, pr.j, d, l, cut - l, effective_radius(p.radius[pr.i], p.radius[pr.j])});
  }
}

}  // namespace granmix
