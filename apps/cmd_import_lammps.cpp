// granmix import-lammps DATA --out SNAP.h5 : a LAMMPS atom_style sphere data file to a snapshot,
// with its material from the options or the data file's title record (never assumed).
// granmix export-lammps SNAP.h5 --out DATA : the reverse, the material recorded in the title.
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "granmix/contact_law.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/lammps_data.hpp"
#include "granmix/snapshot.hpp"

namespace granmix::cli {
namespace {
Register reg("import-lammps", "Convert a LAMMPS data file (atom_style sphere) into a snapshot", [](CLI::App& app) {
  auto in = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto law = std::make_shared<std::string>();
  auto values = std::make_shared<std::map<std::string, double>>();
  app.add_option("data", *in, "LAMMPS data file (uncompressed)")->required();
  app.add_option("--out", *out, "snapshot to write")->required();
  app.add_option("--law", *law, "contact law (else the data file's material record)")
      ->check(CLI::IsMember(contact_law_names()));
  // one option per material parameter ([material] keys, '_' -> '-'); density is the Atoms column
  std::map<std::string, CLI::Option*> opts;
  for (const char* key : {"stiffness", "viscosity", "background_viscosity", "hertz_stiffness", "hertz_restitution",
                          "hertz_max_overlap"}) {
    std::string name = key;
    for (auto& c : name)
      if (c == '_') c = '-';
    opts[key] = app.add_option("--" + name, (*values)[key],
                               std::string("material.") + key + " (else the data file's material record)");
  }
  return [=] {
    MaterialRecord given;
    if (!law->empty()) given.law = *law;
    for (const auto& [key, opt] : opts)
      if (opt->count()) given.values[key] = values->at(key);
    LammpsData d = read_lammps_data_file(*in);
    Snapshot s = std::move(d.snapshot);
    s.material = resolve_material(given, d.recorded, s.material.density, "LAMMPS data " + *in);
    s.stage = "import-lammps";
    write_snapshot(*out, s);
    std::cout << nlohmann::json{{"particles", s.size()}, {"out", *out}, {"law", s.material.law}}.dump() << std::endl;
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
