// granmix step SNAPSHOT.h5 --steps N [--detector NAME] [--out SNAP.h5]
#include <chrono>
#include <cmath>
#include <sstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "degenerate.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/integrator.hpp"
#include "granmix/number_text.hpp"
#include "granmix/protocol.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/system.hpp"

namespace granmix::cli {
namespace {
Register reg("step", "Run N time steps at constant volume from a snapshot (timing, continuation)", [](CLI::App& app) {
  add_threads_option(app);
  struct Opt {
    std::string snap, out, det = "hgrid";
    long long steps = 0;
    double skin = 0.4, dt_fraction = 1.0 / 50.0;
  };
  auto o = std::make_shared<Opt>();
  app.add_option("snapshot", o->snap, "HDF5 snapshot")->required();
  app.add_option("--steps", o->steps, "number of time steps")->required()->check(CLI::NonNegativeNumber);
  add_detector_option(app, "--detector", o->det);
  app.add_option("--skin", o->skin, "Verlet skin in units of the smallest radius (0: detect every step)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--dt-fraction", o->dt_fraction, "time step as a fraction of the smallest t_c")
      ->check(CLI::Validator(
          [](std::string& v) {
            double x = NAN;
            try { x = std::stod(v); } catch (const std::exception&) {}
            // protocol.dt_fraction's range; NaN fails every comparison, so test the good case
            return x > 0.0 && x <= 0.2 ? std::string()
                                       : "value " + v + " not in (0, 0.2] (velocity Verlet needs dt well below the "
                                                        "stability limit of the stiffest contact, (2/pi) t_c)";
          },
          "(0, 0.2]"));
  app.add_option("--out", o->out, "write the final state to this snapshot");
  return [o] {
    const Snapshot s = read_snapshot(o->snap);
    SystemOptions so;
    so.detector = o->det;
    so.skin_factor = o->skin;
    System sys(s, so);
    const auto contacts = require_distinct_centres(s, o->snap, "the contact force");
    const double dt = sys.default_time_step(o->dt_fraction);
    // Without dissipation or deformation the energy stays within the O(dt^2) oscillation of
    // velocity Verlet about its start; damping only removes energy. Kinetic energy above 10x
    // the initial total is a runaway integration, whatever caused it.
    // (the elastic energy from the snapshot's overlaps: evaluating the forces here would
    // re-sort storage and change the trajectory's round-off against earlier versions)
    double e0 = sys.kinetic_energy();
    with_law(sys.contact_law(), [&](const auto& law) {
      for (const auto& c : contacts) e0 += law.potential(c.overlap, effective_radius(s.radius[c.i], s.radius[c.j]));
    });
    struct Runaway : Observer {
      double limit;
      explicit Runaway(double e) : limit(10.0 * e) {}
      void sample(const System& y, const std::string&, double) override { check(y); }
      void check(const System& y) const {
        const double ke = y.kinetic_energy();
        if (!(ke <= limit)) {
          std::ostringstream os;
          os << "unstable dynamics at step " << y.step << ": the kinetic energy " << ke
             << " J exceeds 10x the initial energy (" << limit / 10.0 << " J); reduce --dt-fraction";
          throw std::runtime_error(os.str());
        }
      }
    } runaway(e0);
    double sec = 0.0;
    try {
      const auto t0 = std::chrono::steady_clock::now();
      // the Driver's stability check (non-finite energy, overlaps beyond half a radius) every
      // 1000 steps and at the end; between samples the last half kick waits for the next step,
      // as in the protocol
      Driver d(sys, dt, 1000 * dt);
      d.add_observer(&runaway);
      d.run(double(o->steps) * dt, "step");
      sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      sys.request_stats();
      sys.compute_forces();
      const ForceStats& st = sys.stats();
      bool finite = std::isfinite(sys.kinetic_energy()) && std::isfinite(st.potential);
      for (const auto& x : sys.particles.position) finite = finite && std::isfinite(x.x + x.y + x.z);
      if (!finite) throw std::runtime_error("unstable dynamics: non-finite positions or energy after the last step");
      if (const double lim = with_law(sys.contact_law(), [](const auto& l) { return l.max_overlap_ratio(); });
          st.max_overlap_ratio > lim)
        throw std::runtime_error("unstable dynamics: an overlap of " + gtext(st.max_overlap_ratio) +
                                 " of the smaller radius after the last step (the law's bound: " + gtext(lim) + ")");
      runaway.check(sys);
    } catch (const std::exception& e) {
      // nothing is written: a state from a diverged integration is not a continuation
      throw std::runtime_error(o->snap + ": " + e.what() + " (dt = " + gtext(o->dt_fraction) +
                               " t_c; no --out written)");
    }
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
