// Detection and full-step cost (ns per particle-step) on the paper's mixtures at nu = 0.82:
// N_A = 1000 with N_B = 50 (r_B/r_A = 1: the 1050 monodisperse W1), 1500 (0.32) and 22500
// (0.13, W2), for linked cells and the hierarchical grid in both cross-level directions.
//
//   detect/NB=../<detector>/skin=..   one find_pairs call (what a list rebuild costs), per particle
//   step/NB=../<detector>/skin=..     one velocity-Verlet step: list check (+ rebuild when due),
//                                      forces, integration; static packing, gamma_b = 0.1
//   step_hertz/, compress_hertz/     the same two with material.law = hertz (hgrid, skin 0.4)
//   compress/NB=../<detector>/skin=.. the same while the box compresses at the protocol's rate
//                                      (edot_v t_c(AA) = 1e-4, in.protocol) from a relaxed
//                                      packing at nu_0 = 0.64 (the protocol's loading branch),
//                                      rebuilds included
//
// The counter ns_per_particle_step is wall time per step divided by N, cpu_ns_... the same in
// process CPU time (robust against other jobs on a shared machine). States come from
// tests/support/states.hpp (the LAMMPS peer's W1/W2, and a packing made and cached here for
// N_B = 1500). Run: build/.../bench/bench_engine [--benchmark_filter=REGEX] (see docs/performance.md).
#include <benchmark/benchmark.h>

#include <time.h>

#include <chrono>
#include <map>
#include <memory>
#include <string>

#include "granmix/detector.hpp"
#include "granmix/integrator.hpp"
#include "granmix/system.hpp"
#include "support/states.hpp"

using namespace granmix;

namespace {

const Snapshot& state(int nb, double nu = 0.82) {
  static std::map<std::pair<int, double>, Snapshot> cache;
  auto it = cache.find({nb, nu});
  if (it == cache.end()) it = cache.emplace(std::make_pair(nb, nu), states::packed_mixture(nb, nu)).first;
  return it->second;
}

/// Process CPU time (s): less disturbed than wall time when other jobs share the cores.
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double min_radius(const Snapshot& s) { return *std::min_element(s.radius.begin(), s.radius.end()); }

/// Protocol strain rate per axis (1/s): volumetric edot_v = 1e-4 / t_c(AA), per axis a third.
double protocol_rate(const Material& m) { return 1e-4 / m.contact_duration(states::kRadiusA, states::kRadiusA) / 3.0; }

void detect(benchmark::State& st, int nb, std::string det_name, double skin_factor) {
  const Snapshot& s = state(nb);
  // detection on spatially sorted storage, as the System keeps it
  SystemOptions opt;
  opt.detector = det_name;
  System sys(s, opt);
  sys.compute_forces();
  auto det = make_detector(det_name);
  const double skin = skin_factor * min_radius(s);
  std::vector<Pair> pairs;
  det->find_pairs(sys.box, sys.particles.position, sys.particles.radius, skin, pairs);  // warm-up
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpu_seconds();
  for (auto _ : st) {
    det->find_pairs(sys.box, sys.particles.position, sys.particles.radius, skin, pairs);
    benchmark::DoNotOptimize(pairs.data());
  }
  const double cpu = cpu_seconds() - c0;
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double n = double(s.size());
  st.counters["N"] = n;
  st.counters["pairs_per_particle"] = double(pairs.size()) / n;
  st.counters["ns_per_particle"] = sec * 1e9 / (n * double(st.iterations()));
  st.counters["cpu_ns_per_particle"] = cpu * 1e9 / (n * double(st.iterations()));
  st.counters["detector_MiB"] = double(det->memory_bytes()) / (1 << 20);
}

void step(benchmark::State& st, int nb, std::string det_name, double skin_factor, bool compress,
          const char* law = "linear") {
  // compression starts where the protocol's loading does: a relaxed packing at nu_0 = 0.64
  Snapshot s = compress ? state(nb, 0.64) : state(nb);
  s.material.law = law;
  s.material.hertz_max_overlap = 0.5;  // the packings at nu = 0.82 overlap by up to ~0.3 r
  SystemOptions opt;
  opt.detector = det_name;
  opt.skin_factor = skin_factor;
  System sys(s, opt);
  VelocityVerlet vv;
  const double dt = sys.default_time_step();
  for (int k = 0; k < 20; ++k) vv.step(sys, dt);  // first build, sort, caches
  if (compress) sys.box.set_isotropic_strain_rate(-protocol_rate(sys.material));
  const std::size_t r0 = sys.neighbor_list().rebuilds();
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpu_seconds();
  for (auto _ : st) vv.step_and_continue(sys, dt);  // as the protocol steps between samples
  vv.sync(sys);
  const double cpu = cpu_seconds() - c0;
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double n = double(s.size()), it = double(st.iterations());
  st.counters["N"] = n;
  st.counters["contacts_per_particle"] = double(sys.stats().contacts) / n;
  st.counters["rebuilds_per_1k_steps"] = 1000.0 * double(sys.neighbor_list().rebuilds() - r0) / it;
  st.counters["nu"] = sys.volume_fraction();
  st.counters["ns_per_particle_step"] = sec * 1e9 / (n * it);
  st.counters["cpu_ns_per_particle_step"] = cpu * 1e9 / (n * it);
}

}  // namespace

int main(int argc, char** argv) {
  const int mixtures[] = {50, 1500, 22500};
  const char* detectors[] = {"cells", "hgrid", "hgrid-topdown"};
  for (int nb : mixtures)
    for (const char* d : detectors) {
      const std::string tag = "NB=" + std::to_string(nb) + "/" + d;
      for (double sk : {0.0, 0.4})
        benchmark::RegisterBenchmark(("detect/" + tag + "/skin=" + std::to_string(sk).substr(0, 3)).c_str(),
                                     [=](benchmark::State& s) { detect(s, nb, d, sk); })
            ->Unit(benchmark::kMicrosecond);
      for (double sk : {0.0, 0.4})
        benchmark::RegisterBenchmark(("step/" + tag + "/skin=" + std::to_string(sk).substr(0, 3)).c_str(),
                                     [=](benchmark::State& s) { step(s, nb, d, sk, false); })
            ->Unit(benchmark::kMicrosecond);
      benchmark::RegisterBenchmark(("compress/" + tag + "/skin=0.4/from_nu=0.64").c_str(),
                                   [=](benchmark::State& s) { step(s, nb, d, 0.4, true); })
          ->Unit(benchmark::kMicrosecond);
    }
  // the Hertz law's cost on the same states (hgrid, skin 0.4 r_min)
  for (int nb : mixtures) {
    const std::string tag = "NB=" + std::to_string(nb) + "/hgrid/skin=0.4";
    benchmark::RegisterBenchmark(("step_hertz/" + tag).c_str(),
                                 [=](benchmark::State& s) { step(s, nb, "hgrid", 0.4, false, "hertz"); })
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("compress_hertz/" + tag + "/from_nu=0.64").c_str(),
                                 [=](benchmark::State& s) { step(s, nb, "hgrid", 0.4, true, "hertz"); })
        ->Unit(benchmark::kMicrosecond);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
