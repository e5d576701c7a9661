#include "granmix/mixture.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <unordered_map>

namespace granmix {

double solid_volume(const MixtureConfig& m) {
  const double rb = m.r_a * m.size_ratio();
  return 4.0 / 3.0 * std::numbers::pi * (m.n_a * std::pow(m.r_a, 3) + m.n_b * std::pow(rb, 3));
}

Snapshot make_random_gas(const MixtureConfig& m, const Material& mat, double nu_init, double speed) {
  const double rb = m.r_a * m.size_ratio();
  const double L = std::cbrt(solid_volume(m) / nu_init);
  Snapshot s;
  s.box = Box({L, L, L});
  s.material = mat;
  const std::size_t n = std::size_t(m.n_a) + std::size_t(m.n_b);
  // species order interleaved at random so that storage order carries no size information
  std::vector<std::int32_t> order(n, 1);
  std::fill(order.begin(), order.begin() + m.n_a, 0);
  std::mt19937_64 rng(m.seed);
  std::shuffle(order.begin(), order.end(), rng);
  // insertion: coarse first (they are hardest to place), fines after, each at uniform random
  // positions, rejected while overlapping. Hash grid of edge 2 r_max.
  const int nc = std::max(1, int(std::floor(L / (2.0 * m.r_a))));
  const double cs = L / nc;
  std::vector<std::vector<std::uint32_t>> cells(std::size_t(nc) * nc * nc);
  auto cell_of = [&](const Vec3& p, int k) { return std::min(nc - 1, int(p[k] / cs)); };
  std::uniform_real_distribution<double> U(0.0, L);
  s.position.resize(n);
  s.radius.resize(n);
  s.species = order;
  for (std::size_t i = 0; i < n; ++i) s.radius[i] = order[i] == 0 ? m.r_a : rb;
  std::vector<std::uint32_t> by_size(n);
  for (std::size_t i = 0; i < n; ++i) by_size[i] = std::uint32_t(i);
  std::stable_sort(by_size.begin(), by_size.end(), [&](auto a, auto b) { return s.radius[a] > s.radius[b]; });
  const Box& box = s.box;
  const int reach = nc >= 3 ? 1 : 0;  // with < 3 cells every cell is checked below
  for (std::uint32_t i : by_size) {
    const double ri = s.radius[i];
    bool placed = false;
    for (int attempt = 0; attempt < 100000 && !placed; ++attempt) {
      const Vec3 p{U(rng), U(rng), U(rng)};
      const int c[3] = {cell_of(p, 0), cell_of(p, 1), cell_of(p, 2)};
      bool ok = true;
      auto check_cell = [&](int x, int y, int z) {
        for (std::uint32_t j : cells[(std::size_t(z) * nc + y) * nc + x]) {
          const double cut = ri + s.radius[j];
          if (norm2(box.minimum_image(p - s.position[j])) < cut * cut) return false;
        }
        return true;
      };
      if (reach == 0) {
        for (int z = 0; z < nc && ok; ++z)
          for (int y = 0; y < nc && ok; ++y)
            for (int x = 0; x < nc && ok; ++x) ok = check_cell(x, y, z);
      } else {
        for (int dz = -1; dz <= 1 && ok; ++dz)
          for (int dy = -1; dy <= 1 && ok; ++dy)
            for (int dx = -1; dx <= 1 && ok; ++dx)
              ok = check_cell((c[0] + dx + nc) % nc, (c[1] + dy + nc) % nc, (c[2] + dz + nc) % nc);
      }
      if (ok) {
        s.position[i] = p;
        cells[(std::size_t(c[2]) * nc + c[1]) * nc + c[0]].push_back(i);
        placed = true;
      }
    }
    if (!placed)
      throw std::runtime_error("random insertion failed at nu_init = " + std::to_string(nu_init) +
                               ": lower protocol.nu_init");
  }
  // velocities: Gaussian, zero mean momentum, rms speed `speed`
  std::normal_distribution<double> G(0.0, 1.0);
  s.velocity.resize(n);
  Vec3 p_tot{};
  double msum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    s.velocity[i] = {G(rng), G(rng), G(rng)};
    const double mi = mat.mass(s.radius[i]);
    p_tot += mi * s.velocity[i];
    msum += mi;
  }
  const Vec3 vcm = p_tot / msum;
  double v2 = 0;
  for (auto& v : s.velocity) { v -= vcm; v2 += norm2(v); }
  const double f = v2 > 0 ? speed / std::sqrt(v2 / double(n)) : 0.0;
  for (auto& v : s.velocity) v *= f;
  s.stage = "randomize";
  return s;
}

}  // namespace granmix
