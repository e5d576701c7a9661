// One state of a packing as stored on disk (docs/format.md, "Snapshot file").
#pragma once
#include <cstddef>
#include <cstdint>
#include <iosfwd>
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

/// Reads a snapshot; throws std::runtime_error with a message that names the file and the
/// bad field. Any file, however corrupted, gives an exception (never a crash), and no
/// allocation exceeds what the file's real size can justify.
Snapshot read_snapshot(const std::string& path);
/// What read_snapshot does with the bytes of the file `path` (the file's whole content):
/// `path` only names the file in messages. For in-memory images and the fuzzer.
Snapshot read_snapshot_image(const void* data, std::size_t size, const std::string& path);
/// Writes atomically (AtomicFile: random temporary, fsync, rename); throws on any failure
/// (naming `path`) and leaves no file under `path` then, nor a temporary. String attributes
/// are written fixed-length; files with variable-length ones (older granmix, h5py) still read.
void write_snapshot(const std::string& path, const Snapshot& s);

/// Reads a LAMMPS data file (atom_style sphere; optional .gz is not handled: gunzip first).
/// Type 1 -> species A, type >= 2 -> species B. Density column sets the material density.
Snapshot read_lammps_data(const std::string& path);
/// The same from a stream; `path` only names the data in messages.
Snapshot read_lammps_data(std::istream& in, const std::string& path);
/// Writes a LAMMPS data file (atom_style sphere), types 1 (A) and 2 (B).
void write_lammps_data(const std::string& path, const Snapshot& s);

}  // namespace granmix
