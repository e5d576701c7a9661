// Shared helpers for the engine tests: random packings, the paper's parameters and an
// independent O(N^2) pair finder (Cabana-style: the reference list is built in the test itself,
// not taken from the engine's own brute-force detector).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <numbers>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "granmix/box.hpp"
#include "granmix/detector.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/vec3.hpp"

namespace granmix::testing {

/// Paper parameters (spec.md "System").
inline constexpr double kRadiusA = 1.5e-3;   // m
inline constexpr double kDensity = 2000.0;   // kg/m^3
inline constexpr double kStiffness = 5e8;    // kg/s^2
inline constexpr double kViscosity = 1.0;    // kg/s

inline double sphere_volume(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r; }

/// What a random packing looks like. Positions are uniform in the box and may overlap (the
/// detectors do not care); the box volume follows from the target volume fraction nu.
struct PackingSpec {
  int n_a = 200;                 ///< coarse particles, radius r_a
  int n_b = 0;                   ///< fines, radius size_ratio * r_a (or polydisperse, see below)
  double size_ratio = 1.0;       ///< r_B / r_A
  double nu = 0.64;              ///< solid volume / box volume
  Vec3 aspect{1, 1, 1};          ///< box edge ratios (orthorhombic boxes); scaled to give nu
  bool polydisperse = false;     ///< fines get radii uniform in [size_ratio r_a, r_a]
  std::uint64_t seed = 1;
  double r_a = kRadiusA;
};

/// Random overlapping packing with the requested composition and volume fraction.
inline Snapshot random_packing(const PackingSpec& spec) {
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  Snapshot s;
  const int n = spec.n_a + spec.n_b;
  s.radius.reserve(n);
  s.species.reserve(n);
  double vs = 0.0;
  for (int i = 0; i < spec.n_a; ++i) {
    s.radius.push_back(spec.r_a);
    s.species.push_back(0);
  }
  for (int i = 0; i < spec.n_b; ++i) {
    const double rb = spec.size_ratio * spec.r_a;
    s.radius.push_back(spec.polydisperse ? rb + (spec.r_a - rb) * u01(rng) : rb);
    s.species.push_back(1);
  }
  for (double r : s.radius) vs += sphere_volume(r);
  const double scale = std::cbrt(vs / spec.nu / (spec.aspect.x * spec.aspect.y * spec.aspect.z));
  s.box = Box(spec.aspect * scale);
  const Vec3 L = s.box.lengths();
  s.position.resize(n);
  for (auto& p : s.position) p = {u01(rng) * L.x, u01(rng) * L.y, u01(rng) * L.z};
  // shuffle so that species are interleaved in storage order (detectors must not rely on order)
  std::vector<std::size_t> perm(n);
  for (int i = 0; i < n; ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), rng);
  Snapshot t = s;
  for (int i = 0; i < n; ++i) {
    t.radius[i] = s.radius[perm[i]];
    t.species[i] = s.species[perm[i]];
  }
  return t;
}

/// Random sequential addition of non-overlapping spheres (a granular gas), coarse first.
/// O(N^2) per insertion attempt: for the few hundred particles of a unit test only.
inline Snapshot random_gas(const PackingSpec& spec, double min_gap = 0.0) {
  Snapshot s = random_packing(spec);
  std::mt19937_64 rng(spec.seed * 7919 + 17);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const Vec3 L = s.box.lengths();
  std::vector<std::size_t> order(s.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return s.radius[a] > s.radius[b]; });
  std::vector<std::size_t> placed;
  for (std::size_t i : order) {
    for (int attempt = 0;; ++attempt) {
      if (attempt > 200000) throw std::runtime_error("random_gas: cannot place particle; lower nu");
      const Vec3 p{u01(rng) * L.x, u01(rng) * L.y, u01(rng) * L.z};
      bool ok = true;
      for (std::size_t j : placed) {
        const double c = s.radius[i] + s.radius[j] + min_gap;
        if (norm2(s.box.minimum_image(p - s.position[j])) < c * c) { ok = false; break; }
      }
      if (ok) {
        s.position[i] = p;
        placed.push_back(i);
        break;
      }
    }
  }
  return s;
}

/// Random velocities, each component uniform in [-vmax, vmax], total momentum removed.
inline void random_velocities(Snapshot& s, double vmax, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-vmax, vmax);
  s.velocity.resize(s.size());
  Vec3 p{0, 0, 0};
  double m = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.velocity[i] = {u(rng), u(rng), u(rng)};
    const double mi = sphere_volume(s.radius[i]);
    p += mi * s.velocity[i];
    m += mi;
  }
  for (auto& v : s.velocity) v -= p / m;
}

/// Minimum image written independently of Box (round-half-away; ties at exactly L/2 can never
/// be within a legal cut-off).
inline Vec3 ref_minimum_image(const Vec3& L, Vec3 d) {
  for (int k = 0; k < 3; ++k) d[k] -= L[k] * std::round(d[k] / L[k]);
  return d;
}

using PairSet = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

/// All pairs with |x_i - x_j| < r_i + r_j + skin (minimum image), as sorted (i < j) pairs.
inline PairSet reference_pairs(const Box& box, std::span<const Vec3> x, std::span<const double> r, double skin) {
  PairSet out;
  const Vec3 L = box.lengths();
  for (std::uint32_t i = 0; i < x.size(); ++i)
    for (std::uint32_t j = i + 1; j < x.size(); ++j) {
      const double c = r[i] + r[j] + skin;
      if (norm2(ref_minimum_image(L, x[i] - x[j])) < c * c) out.emplace_back(i, j);
    }
  return out;
}

/// Detector output as sorted (i < j) pairs; duplicates are kept so that tests can see them.
inline PairSet normalized(const std::vector<Pair>& pairs) {
  PairSet out;
  out.reserve(pairs.size());
  for (const auto& p : pairs) out.emplace_back(std::min(p.i, p.j), std::max(p.i, p.j));
  std::sort(out.begin(), out.end());
  return out;
}

/// Pairs of `need` missing from the sorted set `have`.
inline PairSet missing_from(const PairSet& have, const PairSet& need) {
  PairSet miss;
  std::set_difference(need.begin(), need.end(), have.begin(), have.end(), std::back_inserter(miss));
  return miss;
}

inline std::string describe(const PairSet& s, std::size_t max = 5) {
  std::string out;
  for (std::size_t k = 0; k < s.size() && k < max; ++k)
    out += "(" + std::to_string(s[k].first) + "," + std::to_string(s[k].second) + ") ";
  if (s.size() > max) out += "... (" + std::to_string(s.size()) + " in all)";
  return out;
}

/// Snapshot with the paper's material but chosen dashpot / background viscosity.
inline Material paper_material(double gamma = kViscosity, double gamma_b = 0.1) {
  Material m;
  m.density = kDensity;
  m.stiffness = kStiffness;
  m.viscosity = gamma;
  m.background_viscosity = gamma_b;
  return m;
}

/// n^3 equal spheres of the paper's radius on a simple cubic lattice, neighbours overlapping
/// by (1 - squeeze) of the diameter: 6 balanced contacts each, a static and certifiable packing.
inline Snapshot simple_cubic_lattice(int n = 4, double squeeze = 0.99) {
  const double r = kRadiusA, a = 2 * r * squeeze;
  Snapshot s;
  s.box = Box({n * a, n * a, n * a});
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        s.position.push_back({(i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a});
        s.radius.push_back(r);
        s.species.push_back(0);
      }
  s.material = paper_material();
  return s;
}

}  // namespace granmix::testing
