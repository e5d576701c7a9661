// LAMMPS data files (atom_style sphere) as snapshots, and the material record in their title
// line. Code: src/io/lammps_data.cpp.
#pragma once
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "granmix/material.hpp"
#include "granmix/snapshot.hpp"

namespace granmix {

/// Material parameters as a data file's title line records them: after the marker
/// "granmix material:", key=value words whose keys are those of the [material] configuration
/// table (law=linear stiffness=5e+08 ...), density excepted (it is the Atoms column). A data
/// file of LAMMPS' own write_data has no record; each field is absent when not recorded.
struct MaterialRecord {
  std::optional<std::string> law;
  std::map<std::string, double> values;  ///< "stiffness" -> 5e8
  bool empty() const { return !law && values.empty(); }
};
inline constexpr const char* kMaterialMarker = "granmix material:";

/// The parameters `law` reads besides density (linear: stiffness, viscosity,
/// background_viscosity; hertz: hertz_stiffness, hertz_restitution, hertz_max_overlap,
/// background_viscosity). Throws std::invalid_argument for an unknown law.
std::vector<std::string> material_parameters(const std::string& law);
/// "granmix material: law=linear stiffness=500000000 viscosity=1 background_viscosity=0.1": the
/// law and its parameters, each number in the shortest form that reads back to the same double.
std::string material_record_text(const Material& m);
/// The record in a title line (empty when the line has no marker); throws std::invalid_argument
/// naming `origin` for a malformed word, an unknown key or a value that is not a number.
MaterialRecord parse_material_record(const std::string& title, const std::string& origin);
/// The material from `given` (e.g. command-line options) over `recorded` (the file's title),
/// with `density`: every parameter the law needs must be in one of them. Throws
/// std::invalid_argument naming `origin` and each missing parameter (the law too), or the
/// parameter Material::validate refuses.
Material resolve_material(const MaterialRecord& given, const MaterialRecord& recorded, double density,
                          const std::string& origin);

/// A data file's state and the material its title records.
struct LammpsData {
  Snapshot snapshot;         ///< material: Material{} with the Atoms column's density
  MaterialRecord recorded;   ///< from the title line
};
LammpsData read_lammps_data_file(const std::string& path);
LammpsData read_lammps_data_file(std::istream& in, const std::string& path);

/// Reads a LAMMPS data file (atom_style sphere; optional .gz is not handled: gunzip first).
/// Type 1 -> species A, type >= 2 -> species B. Density column sets the material density; the
/// rest of the material is the recorded one where the title records it and the paper's
/// (Material{}) elsewhere: for files of the paper's physics (tests, benchmarks). What a user
/// brings goes through `granmix import-lammps`, which refuses a material it is not told.
Snapshot read_lammps_data(const std::string& path);
/// The same from a stream; `path` only names the data in messages.
Snapshot read_lammps_data(std::istream& in, const std::string& path);
/// Writes a LAMMPS data file (atom_style sphere), types 1 (A) and 2 (B); the title line records
/// the material (material_record_text).
void write_lammps_data(const std::string& path, const Snapshot& s);

}  // namespace granmix
