// LAMMPS data files (atom_style sphere) as snapshots. Code: src/io/lammps_data.cpp.
#pragma once
#include <iosfwd>
#include <string>

#include "granmix/snapshot.hpp"

namespace granmix {

/// Reads a LAMMPS data file (atom_style sphere; optional .gz is not handled: gunzip first).
/// Type 1 -> species A, type >= 2 -> species B. Density column sets the material density.
Snapshot read_lammps_data(const std::string& path);
/// The same from a stream; `path` only names the data in messages.
Snapshot read_lammps_data(std::istream& in, const std::string& path);
/// Writes a LAMMPS data file (atom_style sphere), types 1 (A) and 2 (B).
void write_lammps_data(const std::string& path, const Snapshot& s);

}  // namespace granmix
