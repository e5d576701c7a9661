// granmix's side of the compression comparison with LAMMPS (bench/lammps/compare.py): N steps
// of isotropic compression at the protocol's strain rate from a snapshot, the way
// bench/lammps/in.compress runs LAMMPS (fix deform trate -edot_v/3 per axis, remap x).
//
//   bench_compress SNAP.h5 --steps N [--edot-tc 1e-4] [--warm 200] [--detector hgrid]
//                  [--skin 0.4] [--rate-per-axis R]
//   bench_compress --make-state N_B --nu NU --out FILE.h5
//       writes the paper's mixture N_A = 1000 + N_B relaxed at NU (tests/support/states.hpp,
//       cached in the build tree), the starting state of the compression comparison
//
// edot_tc = edot_v * t_c(AA) (volumetric rate in units of the A-A contact duration, as in
// in.protocol). Prints one JSON line: particles, steps, seconds (wall, timed loop only),
// cpu_seconds, ns_per_particle_step, neighbor_rebuilds, nu_start, nu_end, contacts.
// (Not a Google Benchmark: a fixed number of steps, so that both programs do the same work.)
#include <time.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "granmix/snapshot_hdf5.hpp"
#include "granmix/integrator.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/system.hpp"
#include "support/states.hpp"

using namespace granmix;

namespace {
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}
[[noreturn]] void usage(const char* msg) {
  std::fprintf(stderr, "bench_compress: %s\nusage: bench_compress SNAP.h5 --steps N [--edot-tc 1e-4] [--warm 200] "
                       "[--detector hgrid] [--skin 0.4] [--rate-per-axis R]\n", msg);
  std::exit(2);
}
}  // namespace

int main(int argc, char** argv) {
  std::string snap, det = "hgrid", out;
  long steps = -1, warm = 200, make_nb = -1;
  double edot_tc = 1e-4, skin = 0.4, rate_axis = 0.0, nu = 0.64;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) usage(("missing value after " + a).c_str());
      return argv[++i];
    };
    if (a == "--steps") steps = std::stol(next());
    else if (a == "--edot-tc") edot_tc = std::stod(next());
    else if (a == "--warm") warm = std::stol(next());
    else if (a == "--detector") det = next();
    else if (a == "--skin") skin = std::stod(next());
    else if (a == "--rate-per-axis") rate_axis = std::stod(next());
    else if (a == "--make-state") make_nb = std::stol(next());
    else if (a == "--nu") nu = std::stod(next());
    else if (a == "--out") out = next();
    else if (!a.empty() && a[0] == '-') usage(("unknown option " + a).c_str());
    else snap = a;
  }
  if (make_nb >= 0) {
    if (out.empty()) usage("--make-state needs --out");
    try {
      const Snapshot s = states::packed_mixture(int(make_nb), nu);
      write_snapshot(out, s);
      std::printf("{\"out\": \"%s\", \"particles\": %zu, \"nu\": %.6f}\n", out.c_str(), s.size(),
                  [&] { double v = 0; for (double r : s.radius) v += 4.0 / 3.0 * M_PI * r * r * r; return v / s.box.volume(); }());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_compress: error: %s\n", e.what());
      return 1;
    }
    return 0;
  }
  if (snap.empty() || steps < 0) usage("snapshot and --steps are required");
  try {
    const Snapshot s = read_snapshot(snap);
    SystemOptions opt;
    opt.detector = det;
    opt.skin_factor = skin;
    System sys(s, opt);
    VelocityVerlet vv;
    const double dt = sys.default_time_step();
    for (long k = 0; k < warm; ++k) vv.step(sys, dt);  // static warm-up (as in.compress)
    const double tc_aa = sys.material.contact_duration(1.5e-3, 1.5e-3);
    const double rate = rate_axis != 0.0 ? rate_axis : -edot_tc / tc_aa / 3.0;
    sys.box.set_isotropic_strain_rate(rate);
    const double nu0 = sys.volume_fraction();
    const std::size_t r0 = sys.neighbor_list().rebuilds();
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    for (long k = 0; k < steps; ++k) vv.step_and_continue(sys, dt);  // as the protocol steps between samples
    vv.sync(sys);
    const double cpu = cpu_seconds() - c0;
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double n = double(sys.particles.size());
    std::printf(
        "{\"particles\": %zu, \"steps\": %ld, \"seconds\": %.6f, \"cpu_seconds\": %.6f, \"ns_per_particle_step\": %.3f, "
        "\"cpu_ns_per_particle_step\": %.3f, \"neighbor_rebuilds\": %zu, \"rate_per_axis\": %.6e, \"dt\": %.6e, "
        "\"nu_start\": %.6f, \"nu_end\": %.6f, \"contacts\": %zu, \"detector\": \"%s\", \"skin\": %.3f}\n",
        sys.particles.size(), steps, sec, cpu, steps ? sec * 1e9 / (n * double(steps)) : 0.0,
        steps ? cpu * 1e9 / (n * double(steps)) : 0.0, sys.neighbor_list().rebuilds() - r0, rate, dt, nu0,
        sys.volume_fraction(), sys.stats().contacts, det.c_str(), skin);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_compress: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
