// granmix import-lammps DATA --out SNAP.h5 : a LAMMPS atom_style sphere data file to a snapshot.
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/lammps_data.hpp"
#include "granmix/snapshot.hpp"

namespace granmix::cli {
namespace {
Register reg("import-lammps", "Convert a LAMMPS data file (atom_style sphere) into a snapshot", [](CLI::App& app) {
  auto in = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  app.add_option("data", *in, "LAMMPS data file (uncompressed)")->required();
  app.add_option("--out", *out, "snapshot to write")->required();
  return [=] {
    Snapshot s = read_lammps_data(*in);
    s.stage = "import-lammps";
    write_snapshot(*out, s);
    std::cout << nlohmann::json{{"particles", s.size()}, {"out", *out}}.dump() << std::endl;
  };
}, 90);
Register reg2("export-lammps", "Write a snapshot as a LAMMPS data file (atom_style sphere)", [](CLI::App& app) {
  auto in = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  app.add_option("snapshot", *in, "HDF5 snapshot")->required();
  app.add_option("--out", *out, "LAMMPS data file to write")->required();
  return [=] {
    write_lammps_data(*out, read_snapshot(*in));
    std::cout << nlohmann::json{{"out", *out}}.dump() << std::endl;
  };
}, 91);
}  // namespace
}  // namespace granmix::cli
