// One state of a packing as stored on disk (docs/format.md, "Snapshot file"). Its validation is
// in src/core/snapshot.cpp; reading and writing in snapshot_hdf5.hpp and lammps_data.hpp.
#pragma once
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "granmix/box.hpp"
#include "granmix/contact_history.hpp"
#include "granmix/material.hpp"
#include "granmix/vec3.hpp"

namespace granmix {

struct Snapshot {
  Box box;                                ///< lengths only (the strain rate is not stored)
  std::vector<Vec3> position;             ///< m, in [0, L)
  std::vector<double> radius;             ///< m, > 0
  std::vector<std::int32_t> species;      ///< 0 = A (coarse), 1 = B (fines)
  std::vector<Vec3> velocity;             ///< m/s; empty when the file has none
  /// rad/s; frictional materials only (empty: at rest, or a frictionless material)
  std::vector<Vec3> angular_velocity;
  /// The tangential springs of the touching pairs (frictional materials only), by input index.
  std::vector<ContactRecord> contacts;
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

}  // namespace granmix
