// Time of the pore analyser on a 10^5-particle bidisperse packing (docs/pores.md,
// "Performance"). The packing is random sequential addition of non-overlapping spheres at
// nu = 0.3 (enough for timing: the triangulation cost depends on N, not on the contacts).
//   build/pores/bench/bench_pores [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "granmix/pores.hpp"

using namespace granmix;

namespace {

/// n_a coarse (r_a) and n_b fine (r_b) spheres, no overlaps, volume fraction nu, cubic box.
Snapshot random_packing(std::size_t n_a, std::size_t n_b, double r_a, double r_b, double nu, unsigned seed) {
  const double vs = 4.0 / 3 * std::numbers::pi * (double(n_a) * r_a * r_a * r_a + double(n_b) * r_b * r_b * r_b);
  const double L = std::cbrt(vs / nu);
  Snapshot s;
  s.box = Box({L, L, L});
  // Linked cells of edge >= 2 r_a for the overlap test.
  const int nc = std::max(1, int(L / (2 * r_a)));
  const double h = L / nc;
  std::vector<std::vector<std::uint32_t>> grid(std::size_t(nc) * nc * nc);
  auto cell = [&](int i, int j, int k) -> auto& {
    i = (i % nc + nc) % nc, j = (j % nc + nc) % nc, k = (k % nc + nc) % nc;
    return grid[(std::size_t(i) * nc + j) * nc + k];
  };
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0, L);
  auto place = [&](double r, int species) {
    for (int attempt = 0; attempt < 100000; ++attempt) {
      const Vec3 p{u(g), u(g), u(g)};
      const int ci = int(p.x / h), cj = int(p.y / h), ck = int(p.z / h);
      bool ok = true;
      for (int di = -1; di <= 1 && ok; ++di)
        for (int dj = -1; dj <= 1 && ok; ++dj)
          for (int dk = -1; dk <= 1 && ok; ++dk)
            for (auto q : cell(ci + di, cj + dj, ck + dk)) {
              const double rr = r + s.radius[q];
              if (norm2(s.box.minimum_image(p - s.position[q])) < rr * rr) {
                ok = false;
                break;
              }
            }
      if (!ok) continue;
      cell(ci, cj, ck).push_back(std::uint32_t(s.position.size()));
      s.position.push_back(p);
      s.radius.push_back(r);
      s.species.push_back(species);
      return;
    }
    throw std::runtime_error("bench_pores: could not place a particle");
  };
  for (std::size_t i = 0; i < n_a; ++i) place(r_a, 0);
  for (std::size_t i = 0; i < n_b; ++i) place(r_b, 1);
  return s;
}

const Snapshot& packing() {
  // The paper's r_A; half coarse, half fine with r_B/r_A = 0.37.
  static const Snapshot s = random_packing(50000, 50000, 1.5e-3, 0.37 * 1.5e-3, 0.3, 1);
  return s;
}

void run(benchmark::State& state, PoreSpecies species) {
  const Snapshot& s = packing();
  PoreOptions opt;
  opt.species = species;
  PoreNetwork net;
  for (auto _ : state) {
    net = analyze_pores(s, opt);
    benchmark::DoNotOptimize(net.bodies.data());
  }
  state.counters["particles"] = double(net.particles);
  state.counters["cells"] = double(net.cells);
  state.counters["bodies"] = double(net.bodies.size());
  state.counters["throats"] = double(net.throats.size());
  state.counters["hidden"] = double(net.hidden);
  state.counters["image_points"] = double(net.image_points);
  state.counters["attempts"] = double(net.attempts);
}

void BM_Pores_All_1e5(benchmark::State& state) { run(state, PoreSpecies::kAll); }
void BM_Pores_Coarse_5e4(benchmark::State& state) { run(state, PoreSpecies::kCoarse); }

}  // namespace

BENCHMARK(BM_Pores_All_1e5)->Unit(benchmark::kSecond)->Iterations(3);
BENCHMARK(BM_Pores_Coarse_5e4)->Unit(benchmark::kSecond)->Iterations(3);
BENCHMARK_MAIN();
