#include "granmix/mixture.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <random>
#include <stdexcept>
#include <unordered_map>
#include "granmix/number_text.hpp"

namespace granmix {

double solid_volume(const MixtureConfig& m) {
  const double rb = m.r_a * m.size_ratio();
  return 4.0 / 3.0 * std::numbers::pi * (m.n_a * std::pow(m.r_a, 3) + m.n_b * std::pow(rb, 3));
}

std::uint64_t estimated_run_bytes(const MixtureConfig& m) {
  return kRunBaseBytes + kRunBytesPerParticle * (std::uint64_t(std::max(m.n_a, 0)) + std::uint64_t(std::max(m.n_b, 0)));
}

MemoryLimit available_memory() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  MemoryLimit m{pages > 0 && page > 0 ? std::uint64_t(pages) * std::uint64_t(page) : UINT64_MAX, "physical memory"};
  rlimit lim{};
  if (::getrlimit(RLIMIT_AS, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY && std::uint64_t(lim.rlim_cur) < m.bytes)
    m = {std::uint64_t(lim.rlim_cur), "the address-space limit (ulimit -v)"};
  return m;
}

namespace {
std::string gb(std::uint64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f GB", double(bytes) / 1e9);
  return buf;
}
}  // namespace

void check_memory(const RunConfig& c, Check check, const MemoryLimit& limit) {
  const std::uint64_t available = limit.bytes;
  if (check != Check::sweep) {
    const std::uint64_t need = estimated_run_bytes(c.mixture);
    if (need > available)
      throw std::invalid_argument("config: mixture.n_a + mixture.n_b = " +
                                  std::to_string(std::int64_t(c.mixture.n_a) + c.mixture.n_b) + " particles need about " +
                                  gb(need) + " of memory, more than the " + gb(available) + " of " + limit.what);
    return;
  }
  // the sweep runs its jobs at once: the largest of them may run together
  std::vector<std::uint64_t> need;
  for (const auto& point : sweep_settings(c.sweep)) need.push_back(estimated_run_bytes(with_settings(c, point).mixture));
  std::sort(need.begin(), need.end(), std::greater<>());
  const std::size_t together = std::min<std::size_t>(need.size(), std::size_t(std::max(c.sweep.jobs, 1)));
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i < together; ++i) sum += need[i];
  if (sum > available)
    throw std::invalid_argument("config: sweep: the " + std::to_string(together) +
                                " largest runs of the grid at once (sweep.jobs = " + std::to_string(c.sweep.jobs) +
                                ") need about " + gb(sum) + " of memory, more than the " + gb(available) + " of " +
                                limit.what + (c.sweep.n_b_grid() ? ": lower sweep.jobs or the largest sweep.n_b" : ": lower sweep.jobs or the largest points"));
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
      throw std::runtime_error("random insertion failed at nu_init = " + gtext(nu_init) +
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
