// XDMF 3 description of an HDF5 snapshot, so that ParaView (and VisIt) open the particles
// directly: File > Open `state_nu0.8200.xdmf`, reader "Xdmf3 Reader (Top Level Partition)" or
// "XDMF Reader", then Filters > Point Gaussian (or Glyph, sphere, scale by `radius`, factor 2
// because the glyph's default radius is 0.5), coloured by `species` (0 = A, 1 = B).
//
// The .xdmf file holds no particle data: it points at the datasets of the snapshot
// (docs/format.md, "Snapshot file") by the .h5 file's name relative to itself,
// so the two files move together.
#pragma once
#include <string>

#include "granmix/snapshot.hpp"

namespace granmix {

/// `<dir>/<stem>.xdmf` for `<dir>/<stem>.h5` (any extension is replaced; none: appended).
std::string xdmf_path_for(const std::string& h5_path);

/// The XDMF 3 text for snapshot `s` stored in the file named `h5_file` (as the XDMF refers to
/// it, normally the bare file name). Two grids: "particles" (Polyvertex topology, N vertex
/// cells with their connectivity 0 ... N-1 inline, geometry /particles/position, node attributes radius, species and, when `s` has them,
/// velocity) and "box" (one hexahedron, the periodic box [0, L_x] x [0, L_y] x [0, L_z],
/// inline). Time is s.time.
std::string xdmf_text(const std::string& h5_file, const Snapshot& s);

/// Writes xdmf_path_for(h5_path) for the snapshot `s` that is (or will be) stored at
/// `h5_path`, atomically (temporary file in the same directory renamed into place).
/// Validates `s` first (Snapshot::validate); throws std::runtime_error when the file cannot be
/// written, and leaves no file (nor temporary) behind then.
void write_xdmf(const std::string& h5_path, const Snapshot& s);

}  // namespace granmix
