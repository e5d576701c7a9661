// granmix contacts SNAPSHOT.h5 [--detector NAME] [--out FILE.csv]
#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "command.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/detector.hpp"
#include "granmix/snapshot.hpp"

namespace granmix::cli {
namespace {
Register reg("contacts", "List all overlapping pairs of a snapshot", [](CLI::App& app) {
  auto snap = std::make_shared<std::string>();
  auto det = std::make_shared<std::string>("hgrid");
  auto out = std::make_shared<std::string>();
  app.add_option("snapshot", *snap, "HDF5 snapshot")->required();
  add_detector_option(app, "--detector", *det);
  app.add_option("--out", *out, "CSV file i,j,overlap");
  return [=] {
    const Snapshot s = read_snapshot(*snap);
    auto d = make_detector(*det);
    const auto t0 = std::chrono::steady_clock::now();
    const auto c = find_contacts(*d, s.box, s.position, s.radius);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!out->empty()) {
      std::ostringstream csv;
      csv.precision(17);
      csv << "i,j,overlap\n";
      for (const auto& x : c) csv << x.i << ',' << x.j << ',' << x.overlap << '\n';
      write_file_atomically(*out, csv.str());
    }
    std::cout << nlohmann::json{{"contacts", c.size()}, {"detector", *det}, {"seconds", sec}}.dump() << std::endl;
  };
}, 10);
}  // namespace
}  // namespace granmix::cli
