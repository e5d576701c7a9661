// One state of a packing as stored on disk (contracts.md, "Snapshot file (HDF5), version 1").
#pragma once
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "granmix/box.hpp"
#include "granmix/material.hpp"
#include "granmix/vec3.hpp"

namespace granmix {

struct Snapshot {
  Box box;                                ///< lengths only (the strain rate is not stored)
  std::vector<Vec3> position;             ///< m, in [0, L)
  std::vector<double> radius;             ///< m, > 0
  std::vector<std::int32_t> species;      ///< 0 = A (coarse), 1 = B (fines)
  std::vector<Vec3> velocity;             ///< m/s; empty when the file has none
  Material material;                      ///< paper values when the file has none
  double time = 0.0;                      ///< s
  std::int64_t step = 0;
  std::string stage;
  /// Extra scalar attributes written under /state (e.g. the equilibrium certificate).
  std::map<std::string, double> attributes;

  std::size_t size() const { return position.size(); }
  /// Throws std::invalid_argument naming the field when the data violate the contract.
  void validate() const;
};

/// Reads a snapshot; throws std::runtime_error with a message that names the bad field.
Snapshot read_snapshot(const std::string& path);
/// Writes atomically (temporary file renamed into place); throws on failure and leaves
/// no file under `path` then.
void write_snapshot(const std::string& path, const Snapshot& s);

/// Reads a LAMMPS data file (atom_style sphere; optional .gz is not handled: gunzip first).
/// Type 1 -> species A, type >= 2 -> species B. Density column sets the material density.
Snapshot read_lammps_data(const std::string& path);
/// Writes a LAMMPS data file (atom_style sphere), types 1 (A) and 2 (B).
void write_lammps_data(const std::string& path, const Snapshot& s);

}  // namespace granmix
