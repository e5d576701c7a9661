// Snapshot files (HDF5, docs/format.md "Snapshot file"): reading and writing.
// Code: src/io/snapshot_hdf5.cpp.
#pragma once
#include <cstddef>
#include <string>

#include "granmix/snapshot.hpp"

namespace granmix {

/// Reads a snapshot of format version 1 or 2; throws std::runtime_error with a message that names the file and the
/// bad field. Any file, however corrupted, gives an exception (never a crash), and no
/// allocation exceeds what the file's real size can justify.
Snapshot read_snapshot(const std::string& path);
/// What read_snapshot does with the bytes of the file `path` (the file's whole content):
/// `path` only names the file in messages. For in-memory images and the fuzzer.
Snapshot read_snapshot_image(const void* data, std::size_t size, const std::string& path);
/// Writes format version 2 (H5MD 1.1, docs/format.md) atomically (AtomicFile: random
/// temporary, fsync, rename); throws on any failure (naming `path`) and leaves no file under
/// `path` then, nor a temporary. String attributes are written fixed-length, except the H5MD
/// `unit` attributes (variable-length, as MDAnalysis needs them); the reader never reads those,
/// and files with variable-length strings elsewhere (older granmix, h5py) still read.
void write_snapshot(const std::string& path, const Snapshot& s);

}  // namespace granmix
