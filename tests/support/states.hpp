// Packed states of the paper's mixtures for benchmarks (and long tests): N_A = 1000 with
// N_B = 50 (r_B = r_A: the 1050 monodisperse packing W1), 1500 (r_B/r_A = 0.32) and 22500
// (0.1305, W2) at nu = 0.82. W1 and W2 are the LAMMPS peer's files (../shared/peers/lammps/);
// the N_B = 1500 state is made here by compressing a random gas with the engine, and cached as
// a snapshot so that reruns are fast. Also: tiling a periodic state n x n x n.
#pragma once
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "granmix/snapshot_hdf5.hpp"
#include "granmix/lammps_data.hpp"
#include "granmix/integrator.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/system.hpp"

namespace granmix::states {

inline constexpr double kRadiusA = 1.5e-3;  // m
inline constexpr double kPhi = 0.05;        // V_B / V_A (spec.md "Mixtures")

/// r_B / r_A = (Phi N_A / N_B)^(1/3); N_B = 50 gives 1.
inline double size_ratio(int n_a, int n_b) { return std::cbrt(kPhi * n_a / n_b); }

inline std::string shared_dir() {
#ifdef GRANMIX_SHARED_DIR
  return GRANMIX_SHARED_DIR;
#else
  return "../shared";
#endif
}
inline std::string cache_dir() {
  std::string d;
  if (const char* e = std::getenv("GRANMIX_BENCH_CACHE")) d = e;
#ifdef GRANMIX_BENCH_CACHE_DIR
  if (d.empty()) d = GRANMIX_BENCH_CACHE_DIR;
#endif
  if (d.empty()) d = (std::filesystem::temp_directory_path() / "granmix_bench_cache").string();
  std::filesystem::create_directories(d);
  return d;
}

/// A LAMMPS peer state ("packed_w1" or "packed_w2"), converted once to a snapshot in the cache.
/// W1 ships with the tests (tests/data/); W2 (23500 atoms) only in the peer folder.
inline Snapshot peer_state(const std::string& name) {
  const std::string h5 = cache_dir() + "/" + name + ".h5";
  if (std::filesystem::exists(h5)) return read_snapshot(h5);
  std::string gz = (std::filesystem::path(__FILE__).parent_path().parent_path() / "data" / (name + ".data.gz")).string();
  if (!std::filesystem::exists(gz)) gz = shared_dir() + "/peers/lammps/" + name + ".data.gz";
  if (!std::filesystem::exists(gz)) throw std::runtime_error("peer state not found: " + gz);
  const std::string data = cache_dir() + "/" + name + ".data";
  if (std::system(("gzip -dc '" + gz + "' > '" + data + ".tmp' && mv '" + data + ".tmp' '" + data + "'").c_str()) != 0)
    throw std::runtime_error("cannot gunzip " + gz);
  Snapshot s = read_lammps_data(data);
  s.stage = "lammps-peer " + name;
  write_snapshot(h5, s);
  return s;
}

/// Random sequential addition of non-overlapping spheres in a cubic box (cell grid of edge
/// >= 2 r_max, so O(N)); coarse first, then fines; species interleaved in storage order.
inline Snapshot random_gas(int n_a, int n_b, double rb, double nu, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0, 1);
  const double va = 4.0 / 3.0 * M_PI * std::pow(kRadiusA, 3), vb = 4.0 / 3.0 * M_PI * rb * rb * rb;
  const double L = std::cbrt((n_a * va + n_b * vb) / nu);
  Snapshot s;
  s.box = Box({L, L, L});
  const int nc = std::max(1, int(L / (2 * kRadiusA)));
  const double cs = L / nc;
  std::vector<std::vector<std::uint32_t>> cells(std::size_t(nc) * nc * nc);
  auto cell_of = [&](const Vec3& p, int k) { return std::min(nc - 1, int(p[k] / cs)); };
  auto place = [&](double r, int species) {
    for (int attempt = 0; attempt < 1000000; ++attempt) {
      const Vec3 p{u01(rng) * L, u01(rng) * L, u01(rng) * L};
      const int c[3] = {cell_of(p, 0), cell_of(p, 1), cell_of(p, 2)};
      bool ok = true;
      for (int dz = -1; dz <= 1 && ok; ++dz)
        for (int dy = -1; dy <= 1 && ok; ++dy)
          for (int dx = -1; dx <= 1 && ok; ++dx) {
            const int q = ((c[2] + dz + nc) % nc * nc + (c[1] + dy + nc) % nc) * nc + (c[0] + dx + nc) % nc;
            for (std::uint32_t j : cells[q]) {
              const double cut = r + s.radius[j];
              if (norm2(s.box.minimum_image(p - s.position[j])) < cut * cut) { ok = false; break; }
            }
          }
      if (ok) {
        cells[(c[2] * nc + c[1]) * nc + c[0]].push_back(std::uint32_t(s.size()));
        s.position.push_back(p);
        s.radius.push_back(r);
        s.species.push_back(species);
        return;
      }
    }
    throw std::runtime_error("random_gas: cannot place a particle (nu too high)");
  };
  for (int i = 0; i < n_a; ++i) place(kRadiusA, 0);
  for (int i = 0; i < n_b; ++i) place(rb, 1);
  // interleave species in storage (a real input has no order)
  std::vector<std::size_t> perm(s.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), rng);
  Snapshot t = s;
  for (std::size_t i = 0; i < perm.size(); ++i) {
    t.position[i] = s.position[perm[i]];
    t.radius[i] = s.radius[perm[i]];
    t.species[i] = s.species[perm[i]];
  }
  return t;
}

/// Compresses a gas to nu_target with the engine (strain-controlled box, the fines' mass
/// scaled up to m_A meanwhile so that dt = t_c(AA)/50, as the LAMMPS peer's in.prep does with
/// mscale = 1), relaxes at constant volume, then relaxes again with the true masses.
inline Snapshot compress_gas(Snapshot gas, double nu_target, int compress_steps, int relax_steps,
                             int true_mass_steps, bool verbose = true) {
  const auto t0 = std::chrono::steady_clock::now();
  System sys(gas);
  const double rb = *std::min_element(gas.radius.begin(), gas.radius.end());
  if (rb < kRadiusA) sys.scale_mass(1, std::pow(kRadiusA / rb, 3));
  VelocityVerlet vv;
  double dt = sys.default_time_step();
  const double strain = std::log(nu_target / sys.volume_fraction());  // volumetric
  sys.box.set_isotropic_strain_rate(-strain / 3.0 / (compress_steps * dt));
  long steps = 0;
  while (sys.volume_fraction() < nu_target && steps < 2L * compress_steps) {
    vv.step(sys, dt);
    ++steps;
  }
  sys.box.set_isotropic_strain_rate(0.0);
  // land exactly on nu_target
  sys.scale_box(Vec3{1, 1, 1} * std::cbrt(sys.volume_fraction() / nu_target));
  vv.reset();
  for (int n = 0; n < relax_steps; ++n) vv.step(sys, dt);
  sys.reset_masses();
  vv.reset();
  dt = sys.default_time_step();
  for (int n = 0; n < true_mass_steps; ++n) vv.step(sys, dt);
  if (verbose)
    std::fprintf(stderr, "compress_gas: %zu particles, nu %.4f after %ld + %d + %d steps, E_kin %.3e J, %.1f s\n",
                 sys.particles.size(), sys.volume_fraction(), steps, relax_steps, true_mass_steps,
                 sys.kinetic_energy(), std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  Snapshot out = sys.snapshot();
  out.stage = "packed";
  return out;
}

/// The paper's mixture N_A = 1000 + n_b at volume fraction nu. At nu = 0.82 the LAMMPS peer's
/// states are used where they exist (n_b = 50: W1, 1050 equal spheres; 22500: W2); every other
/// (n_b, nu) is made here (gas at 0.3 -> compressed to nu -> relaxed) and cached.
inline Snapshot packed_mixture(int n_b, double nu = 0.82) {
  const bool peer = std::abs(nu - 0.82) < 1e-12;
  if (peer && n_b == 50) return peer_state("packed_w1");
  if (peer && n_b == 22500) return peer_state("packed_w2");
  char tag[64];
  std::snprintf(tag, sizeof tag, "packed_1000_%d_nu%.3f.h5", n_b, nu);
  const std::string h5 = cache_dir() + "/" + tag;
  if (std::filesystem::exists(h5)) return read_snapshot(h5);
  const double rb = size_ratio(1000, n_b) * kRadiusA;
  Snapshot s = compress_gas(random_gas(1000, n_b, rb, 0.3, 20160000 + n_b), nu, 50000, 20000, 10000);
  write_snapshot(h5, s);
  return s;
}

/// n x n x n periodic copies of a state (the same mixture, n^3 times the particles).
inline Snapshot tile(const Snapshot& s, int n) {
  Snapshot t;
  const Vec3 L = s.box.lengths();
  t.box = Box(L * double(n));
  t.material = s.material;
  const std::size_t m = s.size();
  const std::size_t total = m * std::size_t(n) * n * n;
  t.position.reserve(total);
  t.radius.reserve(total);
  t.species.reserve(total);
  if (!s.velocity.empty()) t.velocity.reserve(total);
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      for (int c = 0; c < n; ++c)
        for (std::size_t i = 0; i < m; ++i) {
          t.position.push_back(s.position[i] + Vec3{a * L.x, b * L.y, c * L.z});
          t.radius.push_back(s.radius[i]);
          t.species.push_back(s.species[i]);
          if (!s.velocity.empty()) t.velocity.push_back(s.velocity[i]);
        }
  return t;
}

}  // namespace granmix::states
