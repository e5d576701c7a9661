// Detector factory and helpers shared by all detectors.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "granmix/detector.hpp"
#include "granmix/number_text.hpp"

namespace granmix {

void check_minimum_image(const Box& box, double max_radius, double skin) {
  const double cut = 2.0 * max_radius + skin;
  if (!(cut < 0.5 * box.min_length()))
    throw std::invalid_argument(
        "detector: box too small for the minimum-image convention: 2 r_max + skin = " +
        gtext(cut) + " m must be below half the shortest box edge (" +
        gtext(0.5 * box.min_length()) + " m)");
}

namespace {

/// Every detector by name, the default first: the one list make_detector and detector_names
/// read.
struct NamedDetector {
  const char* name;
  std::unique_ptr<Detector> (*make)();
};
const NamedDetector kDetectors[] = {
    {"hgrid", [] { return make_hgrid_detector(); }},
    {"cells", make_cell_detector},
    {"hgrid-topdown",
     [] {
       HGridOptions o;
       o.cross_level = HGridOptions::CrossLevel::kCoarserToFiner;
       return make_hgrid_detector(o);
     }},
    {"brute", make_brute_force_detector},
};

}  // namespace

std::unique_ptr<Detector> make_detector(const std::string& name) {
  for (const auto& d : kDetectors)
    if (name == d.name) return d.make();
  std::string known;
  const auto& names = detector_names();
  for (std::size_t i = 0; i < names.size(); ++i)
    known += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  throw std::invalid_argument("unknown detector '" + name + "' (expected " + known + ")");
}

const std::vector<std::string>& detector_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& d : kDetectors) v.emplace_back(d.name);
    return v;
  }();
  return names;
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
