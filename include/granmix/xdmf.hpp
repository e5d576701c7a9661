// XDMF 3 description of an HDF5 snapshot, so that ParaView (and VisIt) open the particles
// directly: File > Open `state_nu0.8200.xdmf`, reader "Xdmf3 Reader (Top Level Partition)" or
// "XDMF Reader", then Filters > Point Gaussian (or Glyph, sphere, scale by `radius`, factor 2
// because the glyph's default radius is 0.5), coloured by `species` (0 = A, 1 = B). The box is
// a file of its own, `state_nu0.8200_box.xdmf` (open it too and show it as a wireframe).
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

/// `<dir>/<stem>_box.xdmf` for `<dir>/<stem>.h5`: the periodic box of the snapshot.
std::string xdmf_box_path_for(const std::string& h5_path);

/// The XDMF 3 text for snapshot `s` stored in the file named `h5_file` (as the XDMF refers to
/// it, normally the bare file name), in the layout of docs/format.md version 2: one grid
/// "particles" (Polyvertex topology, N vertex cells whose connectivity is the id dataset
/// 0 ... N-1, geometry frame 0 of position/value, node attributes radius, species and, when
/// `s` has them, velocity). Time is s.time. The box is not in it (xdmf_box_text): a glyph
/// filter on what this file loads sees the particles only.
std::string xdmf_text(const std::string& h5_file, const Snapshot& s);

/// The XDMF 3 text of the box alone: one hexahedron [0, L_x] x [0, L_y] x [0, L_z], inline.
std::string xdmf_box_text(const Snapshot& s);

/// Writes xdmf_path_for(h5_path) and xdmf_box_path_for(h5_path) for the snapshot `s` that is
/// (or will be) stored at `h5_path`, each atomically (temporary file in the same directory renamed into place).
/// Validates `s` first (Snapshot::validate); throws std::runtime_error when the file cannot be
/// written, and leaves no file (nor temporary) behind then.
void write_xdmf(const std::string& h5_path, const Snapshot& s);

}  // namespace granmix
