// granmix elastic SNAPSHOT.h5 [--method linear|perturbation|both] [--config CONFIG.toml]
//                 [--strain E] [--linear-solver S]
// The 6x6 elastic tensor of a relaxed snapshot (docs/equilibrium.md section 4a): by linear
// response of the static contact network (C, K, G, anisotropy), and/or by small strain
// perturbations of the box relaxed again by the run's own relaxation (the normal block of C,
// K, the pure-shear G). JSON on the last line.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "command.hpp"
#include "degenerate.hpp"
#include "granmix/config.hpp"
#include "granmix/run.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/snapshot_hdf5.hpp"

namespace granmix::cli {
namespace {

Register reg("elastic", "Elastic tensor (6x6, Voigt) of a relaxed snapshot: linear response, strain perturbations, or both",
             [](CLI::App& app) {
  add_threads_option(app);
  struct Opt {
    std::string snap, cfg, method = "linear", solver = "auto";
    double strain = 0.0;
  };
  auto o = std::make_shared<Opt>();
  app.add_option("snapshot", o->snap, "HDF5 snapshot of a relaxed state (e.g. a run's state_nu*.h5)")->required();
  app.add_option("--method", o->method,
                 "linear (the 6x6 tensor by linear response) | perturbation (strain steps of the box, each relaxed "
                 "again: the normal block, K and the pure-shear G) | both (and their relative differences)")
      ->check(CLI::IsMember({"linear", "perturbation", "both"}));
  app.add_option("--config", o->cfg, "TOML configuration whose [protocol] gives the relaxation and the detector "
                                     "(default: the defaults of docs/user-guide.md)");
  app.add_option("--strain", o->strain, "perturbation: the strain of each step (unset or 0: protocol.dnu / nu, the "
                                        "volumetric strain of the perturbation K)")
      ->check(CLI::Range(1e-9, 1e-2));
  app.add_option("--linear-solver", o->solver, "linear: the non-affine solve (auto | cg | ldlt)")
      ->check(CLI::IsMember({"auto", "cg", "ldlt"}));
  return [o] {
    const RunConfig cfg = o->cfg.empty() ? parse_config("") : load_config(o->cfg);
    const Snapshot s = read_snapshot(o->snap);
    require_distinct_centres(s, o->snap, "the elastic tensor");
    nlohmann::json out = elastic_report(cfg, s, o->method, o->strain, o->solver);
    out["snapshot"] = o->snap;
    std::cout << out.dump() << std::endl;
    if (!out["ok"].get<bool>())
      throw std::runtime_error(o->snap + ": no elastic tensor: " + out["message"].get<std::string>());
  };
}, 46);

}  // namespace
}  // namespace granmix::cli
