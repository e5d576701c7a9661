// What the HDF5 writers of src/io share (snapshot_hdf5.cpp, trajectory.cpp): an identifier
// that closes itself, libhdf5's error stack turned into text, and the H5MD 1.1 objects both
// files carry (docs/format.md). Every helper checks each libhdf5 return and throws
// std::runtime_error("cannot write <path>: <object> (HDF5: <reason>)").
#pragma once
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

namespace granmix::h5 {

struct Id {  // closes any HDF5 identifier
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  Id(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
  ~Id() { if (id >= 0 && close) close(id); }
  operator hid_t() const { return id; }
  bool ok() const { return id >= 0; }
  /// Closes now and reports whether the close succeeded (a failed close must not go unseen).
  bool release() {
    const hid_t i = id;
    id = -1;
    return i < 0 || !close || close(i) >= 0;
  }
};

/// libhdf5 prints its error stack to stderr by default; errors are turned into exceptions here.
void quiet();
/// " (HDF5: <innermost description>)" from libhdf5's error stack (cleared), or "".
std::string reason();
[[noreturn]] void wfail(const std::string& path, const std::string& what);

void attr_double(const std::string& path, hid_t obj, const char* name, const double* v, hsize_t n);
void attr_int(const std::string& path, hid_t obj, const char* name, long long v);
void attr_ints(const std::string& path, hid_t obj, const char* name, const std::vector<int>& v);
/// Fixed-length, NUL-terminated, ASCII: readable without a trip through the global heap.
void attr_string(const std::string& path, hid_t obj, const char* name, const std::string& s);
/// A one-dimensional array of fixed-length strings (the box's `boundary`).
void attr_strings(const std::string& path, hid_t obj, const char* name, const std::vector<std::string>& s);
/// The H5MD `unit` attribute ("m", "s", "m s-1"): a variable-length UTF-8 string, which
/// h5py reads as str (a fixed-length one it reads as bytes, which MDAnalysis' unit table
/// does not match).
void attr_unit(const std::string& path, hid_t obj, const char* unit);
/// A new group `name` under `loc` (throws when it cannot be made).
hid_t make_group(const std::string& path, hid_t loc, const char* name);
void close_group(const std::string& path, Id& g, const char* name);
/// A contiguous dataset of shape `dims`; `unit` (H5MD unit attribute) when not null.
void dataset(const std::string& path, hid_t loc, const char* name, hid_t filetype, hid_t memtype, const void* data,
             const std::vector<hsize_t>& dims, const char* unit = nullptr);

/// The H5MD 1.1 `/h5md` group: version [1, 1], author (the login name, or "unknown"),
/// creator granmix with its version, and the modules `units` (SI) and `granmix` with
/// `granmix_module_version` (the version of granmix's own groups in this kind of file).
void write_h5md_group(const std::string& path, hid_t file, int granmix_module_version);
/// The time-independent part of an H5MD particle group: box attributes (dimension 3, periodic
/// boundaries) and the fixed elements radius (m), species and id (0 ... N-1, input order).
void write_particle_constants(const std::string& path, hid_t particles, const std::vector<double>& radius,
                              const std::vector<std::int32_t>& species);

}  // namespace granmix::h5
