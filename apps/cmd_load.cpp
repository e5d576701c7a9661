// granmix load SNAPSHOT.h5 (--path P --strain E | --pressure P) ...: a loading path or an
// isotropic target pressure applied to a state (include/granmix/loading.hpp).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "command.hpp"
#include "granmix/atomic_file.hpp"
#include "granmix/fire.hpp"
#include "granmix/loading.hpp"
#include "granmix/number_text.hpp"
#include "granmix/snapshot_hdf5.hpp"

namespace granmix::cli {
namespace {

Register reg("load", "Load a state along a path (uniaxial, pure shear, isotropic) or to a target pressure", [](CLI::App& app) {
  add_threads_option(app);
  struct Opt {
    std::string snap, path, out, snapshot_out;
    double strain = 0, rate_tc = 1e-4, sample_tc = 10, pressure = 0, tolerance = 1e-3, relax_tol = 1e-6;
  };
  auto o = std::make_shared<Opt>();
  app.add_option("snapshot", o->snap, "HDF5 snapshot (a relaxed state)")->required()->check(CLI::ExistingFile);
  auto* path = app.add_option("--path", o->path, "loading path: uniaxial (compression along z), pure-shear "
                                                  "(extension x, compression y, volume conserved), isotropic");
  app.add_option("--strain", o->strain, "true strain of the loaded axis (uniaxial: z; pure-shear: x; isotropic: "
                                        "volumetric)")
      ->check(CLI::PositiveNumber);
  auto* pressure = app.add_option("--pressure", o->pressure, "isotropic target pressure (Pa): relax, then secant "
                                                             "steps on the volume, each relaxed, until reached")
                       ->check(CLI::PositiveNumber);
  app.add_option("--rate", o->rate_tc, "strain rate in 1/t_c(AA) (the protocol's strain_rate_tc)")
      ->check(CLI::PositiveNumber);
  app.add_option("--sample-every", o->sample_tc, "stress-strain sample interval in t_c(AA)")->check(CLI::PositiveNumber);
  app.add_option("--tolerance", o->tolerance, "relative tolerance of --pressure")->check(CLI::PositiveNumber);
  app.add_option("--relax-tol", o->relax_tol, "FIRE tolerance max|F_i| / <|f_c|> of --pressure's relaxations")
      ->check(CLI::PositiveNumber);
  app.add_option("--out", o->out, "CSV: the stress-strain record (--path) or the relaxed states (--pressure)")->required();
  app.add_option("--snapshot-out", o->snapshot_out, "write the final state to this snapshot");
  path->excludes(pressure);
  return [o] {
    if (o->path.empty() == (o->pressure == 0))
      throw UsageError("give either --path with --strain, or --pressure");
    if (!o->path.empty() && o->strain == 0) throw UsageError("--path needs --strain");
    const LoadingPath lp = o->path.empty() ? LoadingPath::isotropic : parse_loading_path(o->path);
    const Snapshot s = read_snapshot(o->snap);
    System sys(s);
    if (s.radius.empty()) throw std::runtime_error(o->snap + ": the snapshot has no particles");
    // t_c(AA), the protocol's unit of time: the contact of two of the largest spheres
    const double r_a = *std::max_element(s.radius.begin(), s.radius.end());
    const double tc = sys.material.contact_duration(r_a, r_a);
    Driver d(sys, sys.default_time_step(), o->sample_tc * tc);
    std::ostringstream csv;
    nlohmann::json summary;
    if (!o->path.empty()) {
      const auto rec = load_along(d, lp, o->rate_tc / tc, o->strain, o->sample_tc * tc, std::string("load ") + o->path);
      csv << "time,strain_xx,strain_yy,strain_zz,sigma_xx,sigma_yy,sigma_zz,sigma_xy,sigma_xz,sigma_yz,p,nu,"
             "kinetic_energy\n";
      for (const auto& r : rec) {
        csv << exact_text(r.time);
        for (int k = 0; k < 3; ++k) csv << "," << exact_text(r.strain[k]);
        for (int k = 0; k < 3; ++k) csv << "," << exact_text(r.stress[k][k]);
        csv << "," << exact_text(r.stress[0][1]) << "," << exact_text(r.stress[0][2]) << "," << exact_text(r.stress[1][2]) << ","
            << exact_text(r.pressure) << "," << exact_text(r.nu) << "," << exact_text(r.kinetic_energy) << "\n";
      }
      const auto& e = rec.back();
      summary = {{"path", o->path}, {"samples", rec.size()}, {"strain", {e.strain.x, e.strain.y, e.strain.z}},
                 {"sigma", {e.stress[0][0], e.stress[1][1], e.stress[2][2]}}, {"p", e.pressure}, {"nu", e.nu}};
    } else {
      PressureControl pc;
      pc.target = o->pressure;
      pc.tolerance = o->tolerance;
      pc.rate = o->rate_tc / tc;
      FireOptions fo;
      fo.residual_tol = o->relax_tol;
      const PressureResult r = relax_to_pressure(d, pc, [&](System& y) { fire_relax(y, fo); }, "pressure");
      if (!r.converged)
        throw std::runtime_error(o->snap + ": the pressure " + gtext(o->pressure) + " Pa was not reached in " +
                                 std::to_string(r.iterations) + " steps (last " + gtext(r.pressure) + " Pa at nu " +
                                 gtext(r.nu) + "); nothing written");
      csv << "iteration,nu,p\n";
      for (std::size_t i = 0; i < r.history.size(); ++i)
        csv << i << "," << exact_text(r.history[i].first) << "," << exact_text(r.history[i].second) << "\n";
      summary = {{"pressure_target", o->pressure}, {"p", r.pressure}, {"nu", r.nu}, {"iterations", r.iterations}};
    }
    write_file_atomically(o->out, csv.str());
    if (!o->snapshot_out.empty()) {
      Snapshot f = sys.snapshot();
      f.stage = o->path.empty() ? "pressure" : "load " + o->path;
      write_snapshot(o->snapshot_out, f);
    }
    summary["out"] = o->out;
    std::cout << summary.dump() << std::endl;
  };
}, 35);

}  // namespace
}  // namespace granmix::cli
