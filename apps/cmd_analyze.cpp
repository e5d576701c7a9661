// granmix analyze SNAPSHOT.h5 [--contacts-detector NAME]
//                 [--min-contacts 4] [--per-particle] [--out FILE.json]
// Static analysis of one packing (docs/analysis.md). The JSON summary is the last
// line of stdout.
#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/analysis.hpp"
#include "granmix/detector.hpp"
#include "granmix/snapshot.hpp"

namespace granmix::cli {
namespace {
Register reg("analyze", "Static analysis of one packing (rattlers, C*, nu*, fabric, stress, ...)", [](CLI::App& app) {
  add_threads_option(app);
  auto snap = std::make_shared<std::string>();
  auto det = std::make_shared<std::string>("hgrid");
  auto min_contacts = std::make_shared<int>(4);
  auto per_particle = std::make_shared<bool>(false);
  auto out = std::make_shared<std::string>();
  app.add_option("snapshot", *snap, "HDF5 snapshot")->required();
  add_detector_option(app, "--contacts-detector", *det);
  app.add_option("--min-contacts", *min_contacts, "contacts a non-rattler needs (frictionless: 4)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--per-particle", *per_particle,
               "include contacts_per_particle, stable_contacts and non_rattler arrays (in --out, and on stdout)");
  app.add_option("--out", *out, "also write the JSON to this file");
  return [=] {
    const Snapshot s = read_snapshot(*snap);
    const auto t0 = std::chrono::steady_clock::now();
    auto d = make_detector(*det);
    const auto c = find_contacts(*d, s.box, s.position, s.radius);
    AnalysisOptions opt;
    opt.min_contacts = *min_contacts;
    opt.per_particle = *per_particle;
    const StaticAnalysis a = analyze_static(s, c, opt);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    nlohmann::json j = to_json_object(a, *per_particle);
    j["detector"] = *det;
    j["snapshot"] = *snap;
    j["seconds"] = sec;
    const std::string text = j.dump();
    if (!out->empty()) write_file_atomically(*out, text + "\n");
    std::cout << text << std::endl;
  };
}, 20);
}  // namespace
}  // namespace granmix::cli
