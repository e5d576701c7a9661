// granmix pores SNAPSHOT.h5 [--species A|all] [--out FILE.csv] [--no-merge] [--bins N]
// Pore bodies and throats from the regular triangulation (docs/pores.md).
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "command.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/pores.hpp"
#include "granmix/snapshot.hpp"

namespace granmix::cli {
namespace {

nlohmann::json stats_json(const RadiusStats& s) {
  return {{"count", s.count}, {"mean", s.mean}, {"min", s.min}, {"max", s.max}, {"q10", s.q10},
          {"q25", s.q25},     {"q50", s.q50},   {"q75", s.q75}, {"q90", s.q90}};
}

Register reg("pores", "Pore bodies and throats of a snapshot (regular triangulation)", [](CLI::App& app) {
  add_threads_option(app);
  auto snap = std::make_shared<std::string>();
  auto species = std::make_shared<std::string>("all");
  auto out = std::make_shared<std::string>();
  auto no_merge = std::make_shared<bool>(false);
  auto bins = std::make_shared<int>(20);
  app.add_option("snapshot", *snap, "HDF5 snapshot")->required();
  app.add_option("--species", *species, "A (coarse skeleton only) | all")
      ->check(CLI::IsMember({"A", "all"}));
  app.add_option("--out", *out, "CSV file kind,radius,x,y,z (kind = body | throat; m)");
  app.add_flag("--no-merge", *no_merge, "every tetrahedron is a pore body, every facet a throat");
  app.add_option("--bins", *bins, "bins of the body-radius histograms")
      ->check(CLI::Range(1, 100000));
  return [=] {
    const Snapshot s = read_snapshot(*snap);
    PoreOptions opt;
    opt.species = parse_pore_species(*species);
    opt.merge = !*no_merge;
    const auto t0 = std::chrono::steady_clock::now();
    const PoreNetwork net = analyze_pores(s, opt);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    std::vector<double> rb, rt;
    double void_volume = 0;
    std::size_t open_bodies = 0, open_throats = 0;
    for (const auto& b : net.bodies) rb.push_back(b.radius), void_volume += b.void_volume, open_bodies += b.open;
    for (const auto& t : net.throats) rt.push_back(t.radius), open_throats += t.open;
    if (!out->empty()) {
      std::string csv = "kind,radius,x,y,z\n";
      csv.reserve(csv.size() + 90 * (rb.size() + rt.size()));
      char line[160];
      for (const auto& b : net.bodies) {
        std::snprintf(line, sizeof line, "body,%.17g,%.17g,%.17g,%.17g\n", b.radius, b.centre.x, b.centre.y, b.centre.z);
        csv += line;
      }
      for (const auto& t : net.throats) {
        std::snprintf(line, sizeof line, "throat,%.17g,%.17g,%.17g,%.17g\n", t.radius, t.centre.x, t.centre.y, t.centre.z);
        csv += line;
      }
      write_file_atomically(*out, csv);
    }
    // Mean radius of species A, to express the radii in units of r_A.
    double r_a = 0;
    std::size_t n_a = 0;
    for (std::size_t i = 0; i < s.size(); ++i)
      if (s.species[i] == 0) r_a += s.radius[i], ++n_a;
    const auto h = body_histogram(net, *bins);
    nlohmann::json js{{"species", *species},
                      {"merge", opt.merge},
                      {"particles", net.particles},
                      {"bodies", net.bodies.size()},
                      {"throats", net.throats.size()},
                      {"hidden", net.hidden},
                      {"hidden_indices", net.hidden_indices},
                      {"cells", net.cells},
                      {"facets", net.facets},
                      {"cells_without_sphere", net.cells_without_sphere},
                      {"closed_bodies", net.closed_bodies},
                      {"clipped_cells", net.clipped_cells},
                      {"flat_cells", net.flat_cells},
                      {"open_bodies", open_bodies},
                      {"open_throats", open_throats},
                      {"r_A", n_a ? r_a / double(n_a) : 0.0},
                      {"body_radius", stats_json(radius_stats(rb))},
                      {"throat_radius", stats_json(radius_stats(rt))},
                      {"body_histogram", {{"edges", h.edges}, {"number", h.number}, {"volume", h.volume}}},
                      {"void_volume", void_volume},
                      {"void_fraction", void_volume / net.box_volume},
                      {"shell", net.shell},
                      {"image_points", net.image_points},
                      {"seconds", sec}};
    std::cout << js.dump() << std::endl;
  };
}, 30);

}  // namespace
}  // namespace granmix::cli
