// Contact detection: every detector answers the same question behind one interface.
// Code: the interface and make_detector in src/contact/detector.cpp, one file per detector
// (brute_force.cpp, hgrid.cpp; the cell list is hgrid with one level).
#pragma once
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "granmix/box.hpp"
#include "granmix/vec3.hpp"

namespace granmix {

/// A candidate pair, each unordered pair reported once (i != j; no order promised).
struct Pair {
  std::uint32_t i, j;
  friend bool operator==(const Pair&, const Pair&) = default;
};

/// Finds all pairs with |x_i - x_j| < r_i + r_j + skin under the minimum-image convention.
/// Requires r_i + r_j + skin < L_min / 2 for every pair (checked; a box too small for the
/// minimum-image convention is an error, not a silent miss).
class Detector {
 public:
  virtual ~Detector() = default;
  virtual std::string name() const = 0;
  /// Clears `out` and fills it.
  virtual void find_pairs(const Box& box, std::span<const Vec3> position,
                          std::span<const double> radius, double skin, std::vector<Pair>& out) = 0;
  /// Bytes of memory the detector keeps between calls (for scaling reports).
  virtual std::size_t memory_bytes() const { return 0; }
};

/// O(N^2) reference.
std::unique_ptr<Detector> make_brute_force_detector();
/// Single-level linked cells with cell edge >= 2 r_max + skin.
std::unique_ptr<Detector> make_cell_detector();

/// Hierarchical grid (Ogarko & Luding 2012): one level per size class.
struct HGridOptions {
  enum class CrossLevel {
    kFinerToCoarser,  ///< each particle searches its own level and every coarser level
    kCoarserToFiner,  ///< each particle searches its own level and every finer level
  };
  CrossLevel cross_level = CrossLevel::kFinerToCoarser;
  /// Radii r within one level satisfy r_max_level / r <= max_level_ratio. 2 keeps A and B of
  /// the paper's mixtures on separate levels once r_B/r_A < 0.5.
  double max_level_ratio = 2.0;
};
std::unique_ptr<Detector> make_hgrid_detector(HGridOptions opt = {});

/// By name: "brute", "cells", "hgrid" (finer-to-coarser), "hgrid-topdown" (coarser-to-finer).
std::unique_ptr<Detector> make_detector(const std::string& name);
/// The names make_detector knows, the default "hgrid" first: every choice of a detector (the
/// commands' options, the protocol.detector key) offers these.
const std::vector<std::string>& detector_names();

/// Throws std::invalid_argument when the largest possible cut-off violates minimum image.
void check_minimum_image(const Box& box, double max_radius, double skin);

/// Contact = actual overlap > 0.
struct Contact {
  std::uint32_t i, j;   ///< i < j
  double overlap;       ///< r_i + r_j - |d_ij| > 0, m
};
/// All contacts (overlap > 0), i < j, sorted by (i, j).
std::vector<Contact> find_contacts(Detector& det, const Box& box, std::span<const Vec3> position,
                                   std::span<const double> radius);

}  // namespace granmix
