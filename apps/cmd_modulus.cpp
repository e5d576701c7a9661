// granmix modulus SNAPSHOT.h5 [--config CONFIG.toml] [--method linear|perturbation|both]
// Bulk modulus of a relaxed snapshot by the run's own code (bulk_modulus_columns): the
// linear-response K, the paper's perturbation K, or both with each method's wall time (K then by
// protocol.bulk_modulus, as in states.csv). JSON on the last line.
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "command.hpp"
#include "degenerate.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/config.hpp"
#include "granmix/run.hpp"
#include "granmix/snapshot.hpp"

namespace granmix::cli {
namespace {

Register reg("modulus", "Bulk modulus of a relaxed snapshot: linear response, the paper's perturbation, or both",
             [](CLI::App& app) {
  add_threads_option(app);
  struct Opt { std::string snap, cfg, method = "both"; };
  auto o = std::make_shared<Opt>();
  app.add_option("snapshot", o->snap, "HDF5 snapshot of a relaxed state (e.g. a run's state_nu*.h5)")->required();
  app.add_option("--config", o->cfg, "TOML configuration whose [protocol] gives dnu, the relaxation and the detector "
                                     "(default: the defaults of docs/user-guide.md)");
  app.add_option("--method", o->method,
                 "linear | perturbation | both; with both, K (and K_AA, ...) is by protocol.bulk_modulus of --config "
                 "(default perturbation), as the K of states.csv, and K_method names it")
      ->check(CLI::IsMember({"linear", "perturbation", "both"}));
  return [o] {
    RunConfig cfg = o->cfg.empty() ? parse_config("") : load_config(o->cfg);
    // K means what it means in states.csv: the run's method, the other one beside it
    if (o->method != "both") cfg.protocol.bulk_modulus = o->method;
    cfg.protocol.bulk_modulus_crosscheck = o->method == "both";
    const Snapshot s = read_snapshot(o->snap);
    require_distinct_centres(s, o->snap, "the bulk modulus");
    nlohmann::json out = bulk_modulus_columns(cfg, s);
    if (o->method == "both" && out.contains("K_linear") && out.contains("K_perturbation"))
      out["K_rel_difference"] =
          (out["K_perturbation"].get<double>() - out["K_linear"].get<double>()) / out["K_linear"].get<double>();
    out["particles"] = s.size();
    out["snapshot"] = o->snap;
    // a K that is not a finite number is not a result, whatever the method reported
    std::string bad;
    for (const std::string m : {"linear", "perturbation"}) {
      const std::string k = "K_" + m;
      if (!out.contains(k + "_ok")) continue;
      const bool finite = out.contains(k) && out[k].is_number() && std::isfinite(out[k].get<double>());
      if (out[k + "_ok"].get<bool>() && !finite) out[k + "_ok"] = false;
      if (!out[k + "_ok"].get<bool>()) {
        const std::string why = out.contains(k + "_error") ? out[k + "_error"].get<std::string>()
                                : finite                   ? std::string("the relaxation after the perturbation did not converge")
                                                           : std::string("K is not a finite number");
        bad += (bad.empty() ? "" : "; ") + m + " K: " + why;
      }
    }
    for (auto& [k, v] : out.items())  // JSON numbers must be finite
      if (v.is_number_float() && !std::isfinite(v.get<double>())) v = nullptr;
    std::cout << out.dump() << std::endl;
    if (!bad.empty()) throw std::runtime_error(o->snap + ": no bulk modulus: " + bad);
  };
}, 45);

}  // namespace
}  // namespace granmix::cli
