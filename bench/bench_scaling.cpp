// Scaling: the paper's mixtures at nu = 0.82 replicated n x n x n (periodic tiles of the
// packed state) up to ~1e5 and ~1e6 particles. The cost per particle-step should stay flat
// (linear total cost) and the peak memory at 1e6 particles under 1 GiB.
//
//   scaling/NB=<n_b>/tiles=<n>   one velocity-Verlet step (static packing, default skin)
//
// Counters: N, ns_per_particle_step (wall), cpu_ns_per_particle_step (process CPU), peak_rss_MiB
// (getrusage ru_maxrss of the whole process so far: run one large case per process, e.g.
// --benchmark_filter='NB=22500/tiles=4$', to read the peak of that case alone), rss_MiB (resident
// set after the run, /proc/self/statm) and engine_MiB (neighbour list + detector, as reported).
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

#include "granmix/integrator.hpp"
#include "granmix/system.hpp"
#include "support/states.hpp"

using namespace granmix;

namespace {

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // KiB on Linux
}
double rss_mib() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, resident = 0;
  f >> pages >> resident;
  return double(resident) * double(sysconf(_SC_PAGESIZE)) / (1 << 20);
}

void scaling(benchmark::State& st, int nb, int tiles) {
  Snapshot s = states::tile(states::packed_mixture(nb), tiles);
  SystemOptions opt;  // defaults: hgrid, skin 0.4 r_min
  System sys(s, opt);
  s = Snapshot{};  // keep only what a run keeps: the System (cmd_step also holds its input)
  VelocityVerlet vv;
  const double dt = sys.default_time_step();
  for (int k = 0; k < 3; ++k) vv.step(sys, dt);
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpu_seconds();
  for (auto _ : st) vv.step_and_continue(sys, dt);  // as the protocol steps between samples
  vv.sync(sys);
  const double cpu = cpu_seconds() - c0;
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double n = double(sys.particles.size()), it = double(st.iterations());
  st.counters["N"] = n;
  st.counters["ns_per_particle_step"] = sec * 1e9 / (n * it);
  st.counters["cpu_ns_per_particle_step"] = cpu * 1e9 / (n * it);
  st.counters["peak_rss_MiB"] = peak_rss_mib();
  st.counters["rss_MiB"] = rss_mib();
  st.counters["engine_MiB"] = double(sys.neighbor_list().memory_bytes()) / (1 << 20);
  st.counters["contacts_per_particle"] = double(sys.stats().contacts) / n;
}

}  // namespace

int main(int argc, char** argv) {
  // (n_b, tiles): 1050 -> 8.4k, 131k, 360k, 1.05M; 2500 -> 20k, 160k, 540k, 1.28M; 23500 -> 188k, 635k, 1.5M
  const std::pair<int, std::vector<int>> cases[] = {{50, {1, 2, 5, 7, 10}}, {1500, {1, 2, 4, 6, 8}}, {22500, {1, 2, 3, 4}}};
  for (const auto& [nb, tl] : cases)
    for (int t : tl)
      benchmark::RegisterBenchmark(("scaling/NB=" + std::to_string(nb) + "/tiles=" + std::to_string(t)).c_str(),
                                   [nb = nb, t](benchmark::State& s) { scaling(s, nb, t); })
          ->Unit(benchmark::kMillisecond);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
