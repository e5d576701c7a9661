// Detector factory and helpers shared by all detectors.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "granmix/detector.hpp"

namespace granmix {

void check_minimum_image(const Box& box, double max_radius, double skin) {
  const double cut = 2.0 * max_radius + skin;
  if (!(cut < 0.5 * box.min_length()))
    throw std::invalid_argument(
        "detector: box too small for the minimum-image convention: 2 r_max + skin = " +
        std::to_string(cut) + " m must be below half the shortest box edge (" +
        std::to_string(0.5 * box.min_length()) + " m)");
}

std::unique_ptr<Detector> make_detector(const std::string& name) {
  if (name == "brute") return make_brute_force_detector();
  if (name == "cells") return make_cell_detector();
  if (name == "hgrid") return make_hgrid_detector();
  if (name == "hgrid-topdown") {
    HGridOptions o;
    o.cross_level = HGridOptions::CrossLevel::kCoarserToFiner;
    return make_hgrid_detector(o);
  }
  throw std::invalid_argument("unknown detector '" + name + "' (expected brute, cells, hgrid or hgrid-topdown)");
}

std::vector<Contact> find_contacts(Detector& det, const Box& box, std::span<const Vec3> x,
                                   std::span<const double> r) {
  std::vector<Pair> pairs;
  det.find_pairs(box, x, r, 0.0, pairs);
  std::vector<Contact> c;
  c.reserve(pairs.size());
  for (auto p : pairs) {
    const double d = norm(box.minimum_image(x[p.i] - x[p.j]));
    const double ov = r[p.i] + r[p.j] - d;
    if (ov > 0) c.push_back({std::min(p.i, p.j), std::max(p.i, p.j), ov});
  }
  std::sort(c.begin(), c.end(), [](const Contact& a, const Contact& b) {
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
  return c;
}

}  // namespace granmix
