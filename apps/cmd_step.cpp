// granmix step SNAPSHOT.h5 --steps N [--detector cells|hgrid] [--out SNAP.h5]
#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "granmix/integrator.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/system.hpp"

namespace granmix::cli {
namespace {
Register reg("step", "Run N time steps at constant volume from a snapshot (timing, continuation)", [](CLI::App& app) {
  struct Opt {
    std::string snap, out, det = "hgrid";
    long long steps = 0;
    double skin = 0.4, dt_fraction = 1.0 / 50.0;
  };
  auto o = std::make_shared<Opt>();
  app.add_option("snapshot", o->snap, "HDF5 snapshot")->required();
  app.add_option("--steps", o->steps, "number of time steps")->required()->check(CLI::NonNegativeNumber);
  app.add_option("--detector", o->det, "cells | hgrid | hgrid-topdown | brute")
      ->check(CLI::IsMember({"brute", "cells", "hgrid", "hgrid-topdown"}));
  app.add_option("--skin", o->skin, "Verlet skin in units of the smallest radius (0: detect every step)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--dt-fraction", o->dt_fraction, "time step as a fraction of the smallest t_c")
      ->check(CLI::PositiveNumber);
  app.add_option("--out", o->out, "write the final state to this snapshot");
  return [o] {
    const Snapshot s = read_snapshot(o->snap);
    SystemOptions so;
    so.detector = o->det;
    so.skin_factor = o->skin;
    System sys(s, so);
    VelocityVerlet vv;
    const double dt = sys.default_time_step(o->dt_fraction);
    const auto t0 = std::chrono::steady_clock::now();
    // as the protocol steps between its samples: the last half kick waits for the next step
    for (long long k = 0; k < o->steps; ++k) vv.step_and_continue(sys, dt);
    vv.sync(sys);
    if (o->steps == 0) sys.compute_forces();
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!o->out.empty()) {
      Snapshot f = sys.snapshot();
      f.stage = "step";
      write_snapshot(o->out, f);
    }
    const double n = double(sys.particles.size());
    std::cout << nlohmann::json{{"particles", sys.particles.size()},
                                {"steps", o->steps},
                                {"seconds", sec},
                                {"ns_per_particle_step", o->steps > 0 ? sec * 1e9 / (n * double(o->steps)) : 0.0},
                                {"contacts", sys.stats().contacts},
                                {"dt", dt},
                                {"detector", o->det},
                                {"neighbor_rebuilds", sys.neighbor_list().rebuilds()},
                                {"neighbor_pairs", sys.neighbor_list().pairs().size()},
                                {"kinetic_energy", sys.kinetic_energy()},
                                {"potential_energy", sys.stats().potential},
                                {"pressure", sys.pressure()}}
                     .dump()
              << std::endl;
  };
}, 20);
}  // namespace
}  // namespace granmix::cli
