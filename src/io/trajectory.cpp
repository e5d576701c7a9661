// H5MD trajectory of a run and its XDMF temporal collection (include/granmix/trajectory.hpp,
// docs/format.md "Trajectory file").
#include "granmix/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "granmix/atomic_file.hpp"
#include "granmix/xdmf.hpp"
#include "hdf5_common.hpp"

namespace fs = std::filesystem;

#include "xdmf_grids.hpp"

namespace granmix {
namespace {

using h5::Id;
const char* const kGroup = "/particles/trajectory";
const char* const kFormat = "granmix-trajectory";

// The per-frame datasets: each has the frame as its first dimension.
const char* const kPosition = "/particles/trajectory/position/value";
const char* const kVelocity = "/particles/trajectory/velocity/value";
const char* const kEdges = "/particles/trajectory/box/edges/value";
const char* const kStep = "/particles/trajectory/position/step";
const char* const kTime = "/particles/trajectory/position/time";

[[noreturn]] void tfail(const std::string& path, const std::string& what) {
  throw std::runtime_error("trajectory " + path + ": " + what + h5::reason());
}

// File access without libhdf5's file locks: a viewer (ParaView, h5py) that holds the file
// open must not make the run's next append fail.
hid_t unlocked_fapl() {
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl >= 0 && H5Pset_file_locking(fapl, 0, 1) < 0) {
    H5Pclose(fapl);
    return -1;
  }
  return fapl;
}

// A chunked dataset of shape (0, tail...) growing along its first dimension.
void extendable(const std::string& path, hid_t loc, const char* name, hid_t type, const std::vector<hsize_t>& tail,
                hsize_t chunk_frames, const char* unit) {
  std::vector<hsize_t> dims{0}, max{H5S_UNLIMITED}, chunk{chunk_frames};
  for (hsize_t t : tail) {
    dims.push_back(t);
    max.push_back(t);
    chunk.push_back(std::max<hsize_t>(t, 1));
  }
  Id sp(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), max.data()), H5Sclose);
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (!sp.ok() || !dcpl.ok() || H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()) < 0)
    h5::wfail(path, std::string("dataset ") + name);
  Id d(H5Dcreate2(loc, name, type, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT), H5Dclose);
  if (!d.ok()) h5::wfail(path, std::string("dataset ") + name);
  if (unit) h5::attr_unit(path, d, unit);
  if (!d.release()) h5::wfail(path, std::string("dataset ") + name);
}

// Sets the first dimension of dataset `name` to `frames` and writes row frames - 1.
void write_row(const std::string& path, hid_t f, const char* name, hid_t memtype, const void* data, hsize_t frames) {
  Id d(H5Dopen2(f, name, H5P_DEFAULT), H5Dclose);
  if (!d.ok()) h5::wfail(path, std::string("dataset ") + name);
  hsize_t dims[3] = {0, 0, 0};
  {
    Id sp(H5Dget_space(d), H5Sclose);
    const int rank = sp.ok() ? H5Sget_simple_extent_dims(sp, dims, nullptr) : -1;
    if (rank < 1 || rank > 3) h5::wfail(path, std::string("dataset ") + name);
  }
  dims[0] = frames;
  if (H5Dset_extent(d, dims) < 0) h5::wfail(path, std::string("extending ") + name);
  Id fs_(H5Dget_space(d), H5Sclose);
  const int rank = fs_.ok() ? H5Sget_simple_extent_ndims(fs_) : -1;
  hsize_t start[3] = {frames - 1, 0, 0}, count[3] = {1, dims[1], dims[2]};
  Id ms(H5Screate_simple(rank, count, nullptr), H5Sclose);
  if (rank < 1 || !ms.ok() || H5Sselect_hyperslab(fs_, H5S_SELECT_SET, start, nullptr, count, nullptr) < 0 ||
      H5Dwrite(d, memtype, ms, fs_, H5P_DEFAULT, data) < 0 || !d.release())
    h5::wfail(path, std::string("frame of ") + name);
}

// A whole numeric dataset (the reader of a file this code wrote).
template <class T>
std::vector<T> read_all(const std::string& path, hid_t f, const char* name, hid_t memtype, std::vector<hsize_t>& dims) {
  Id d(H5Dopen2(f, name, H5P_DEFAULT), H5Dclose);
  Id sp(d.ok() ? H5Dget_space(d) : -1, H5Sclose);
  const int rank = sp.ok() ? H5Sget_simple_extent_ndims(sp) : -1;
  if (rank < 1 || rank > 3) tfail(path, std::string("cannot read ") + name);
  dims.assign(rank, 0);
  H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
  std::size_t count = 1;
  for (hsize_t x : dims) count *= x;
  std::vector<T> v(count);
  if (count > 0 && H5Dread(d, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    tfail(path, std::string("cannot read ") + name);
  return v;
}

struct Contents {
  std::vector<double> times;
  std::vector<Vec3> boxes;
  std::size_t n = 0;
};

// The frames of an open trajectory file; throws when it is not a granmix trajectory.
Contents read_contents(const std::string& path, hid_t f) {
  Contents c;
  if (H5Aexists(f, "format") <= 0) tfail(path, "not a granmix trajectory (no attribute /format)");
  {
    Id a(H5Aopen(f, "format", H5P_DEFAULT), H5Aclose);
    Id t(a.ok() ? H5Aget_type(a) : -1, H5Tclose);
    char buf[64] = {};
    const std::size_t size = t.ok() ? H5Tget_size(t) : 0;
    if (size == 0 || size >= sizeof buf || H5Tget_class(t) != H5T_STRING || H5Tis_variable_str(t) != 0 ||
        H5Aread(a, t, buf) < 0 || std::string(buf) != kFormat)
      tfail(path, std::string("not a granmix trajectory (attribute /format is not \"") + kFormat + "\")");
  }
  std::vector<hsize_t> dims;
  c.times = read_all<double>(path, f, kTime, H5T_NATIVE_DOUBLE, dims);
  std::vector<hsize_t> pdims;
  {
    Id d(H5Dopen2(f, kPosition, H5P_DEFAULT), H5Dclose);
    Id sp(d.ok() ? H5Dget_space(d) : -1, H5Sclose);
    pdims.assign(3, 0);
    if (!sp.ok() || H5Sget_simple_extent_ndims(sp) != 3 || H5Sget_simple_extent_dims(sp, pdims.data(), nullptr) != 3)
      tfail(path, std::string("cannot read ") + kPosition);
  }
  c.n = pdims[1];
  const auto e = read_all<double>(path, f, kEdges, H5T_NATIVE_DOUBLE, dims);
  if (dims.size() != 3 || dims[1] != 3 || dims[2] != 3) tfail(path, std::string("cannot read ") + kEdges);
  // an append cut short leaves some per-frame datasets one row longer: the complete frames
  // are those that every dataset has (the next append overwrites the rest)
  c.times.resize(std::min<std::size_t>({c.times.size(), dims[0], pdims[0]}));
  for (std::size_t k = 0; k < c.times.size(); ++k) c.boxes.push_back({e[9 * k], e[9 * k + 4], e[9 * k + 8]});
  return c;
}

void create(const std::string& path, const Snapshot& s) {
  Id fapl(unlocked_fapl(), H5Pclose);
  if (!fapl.ok()) h5::wfail(path, "cannot set up the HDF5 writer");
  Id f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), H5Fclose);
  if (!f.ok()) h5::wfail(path, "cannot create the HDF5 file");
  h5::attr_string(path, f, "format", kFormat);
  h5::attr_int(path, f, "version", 1);
  h5::write_h5md_group(path, f, 1);
  const hsize_t n = s.size();
  {
    Id particles(h5::make_group(path, f, "particles"), H5Gclose);
    Id g(h5::make_group(path, particles, "trajectory"), H5Gclose);
    h5::write_particle_constants(path, g, s.radius, s.species);
    // frames of the particle data one chunk each; the clock and the box in chunks of 256 frames
    const hsize_t frames_per_chunk = 256;
    {
      Id e(h5::make_group(path, g, "position"), H5Gclose);
      extendable(path, e, "value", H5T_IEEE_F64LE, {n, 3}, 1, "m");
      extendable(path, e, "step", H5T_STD_I64LE, {}, frames_per_chunk, nullptr);
      extendable(path, e, "time", H5T_IEEE_F64LE, {}, frames_per_chunk, "s");
      h5::close_group(path, e, "position");
    }
    auto link_clock = [&](hid_t element, const char* name) {
      for (const char* what : {"step", "time"})
        if (H5Lcreate_hard(g, (std::string("position/") + what).c_str(), element, what, H5P_DEFAULT, H5P_DEFAULT) < 0)
          h5::wfail(path, std::string("link ") + name + "/" + what);
    };
    {
      Id e(h5::make_group(path, g, "velocity"), H5Gclose);
      extendable(path, e, "value", H5T_IEEE_F64LE, {n, 3}, 1, "m s-1");
      link_clock(e, "velocity");
      h5::close_group(path, e, "velocity");
    }
    {
      Id b(H5Gopen2(g, "box", H5P_DEFAULT), H5Gclose);
      if (!b.ok()) h5::wfail(path, "group box");
      Id e(h5::make_group(path, b, "edges"), H5Gclose);
      extendable(path, e, "value", H5T_IEEE_F64LE, {3, 3}, frames_per_chunk, "m");
      link_clock(e, "box/edges");
      h5::close_group(path, e, "box/edges");
      h5::close_group(path, b, "box");
    }
    h5::close_group(path, g, kGroup);
    h5::close_group(path, particles, "/particles");
  }
  {
    Id gm(h5::make_group(path, f, "granmix"), H5Gclose);
    Id g(h5::make_group(path, gm, "material"), H5Gclose);
    h5::attr_double(path, g, "density", &s.material.density, 1);
    h5::attr_double(path, g, "stiffness", &s.material.stiffness, 1);
    h5::attr_double(path, g, "viscosity", &s.material.viscosity, 1);
    h5::attr_double(path, g, "background_viscosity", &s.material.background_viscosity, 1);
    h5::attr_string(path, g, "law", s.material.law);
    h5::close_group(path, g, "/granmix/material");
    h5::close_group(path, gm, "/granmix");
  }
  if (!f.release()) h5::wfail(path, "cannot close the HDF5 file");
}

}  // namespace

std::string trajectory_xdmf_text(const std::string& h5_file, std::size_t n, const std::vector<double>& times) {
  const std::string f = xml::escape(h5_file);
  std::ostringstream o;
  o << xml::header() << "    <Information Name=\"format\" Value=\"granmix-trajectory 1\"/>\n"
    << "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < times.size(); ++k)
    xml::particle_grid(o, "      ", "frame " + std::to_string(k), f, n, times[k], k, times.size(), true);
  o << "    </Grid>\n" << xml::footer();
  return o.str();
}

std::string trajectory_box_xdmf_text(const std::vector<double>& times, const std::vector<Vec3>& box_lengths) {
  std::ostringstream o;
  o << xml::header() << "    <Grid Name=\"box\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < times.size(); ++k)
    xml::box_grid(o, "      ", "box " + std::to_string(k), k < box_lengths.size() ? box_lengths[k] : Vec3{}, times[k]);
  o << "    </Grid>\n" << xml::footer();
  return o.str();
}

TrajectoryWriter::TrajectoryWriter(std::string h5_path) : path_(std::move(h5_path)) {}

std::vector<double> trajectory_frame_times(const std::string& h5_path) {
  h5::quiet();
  Id fapl(unlocked_fapl(), H5Pclose);
  Id f(fapl.ok() ? H5Fopen(h5_path.c_str(), H5F_ACC_RDONLY, fapl) : -1, H5Fclose);
  if (!f.ok()) tfail(h5_path, "cannot open (not a readable HDF5 file)");
  return read_contents(h5_path, f).times;
}

std::vector<double> TrajectoryWriter::frame_times() const {
  if (!fs::exists(path_)) return {};
  return trajectory_frame_times(path_);
}

void TrajectoryWriter::append(const Snapshot& s) {
  s.validate();
  h5::quiet();
  const std::string& path = path_;
  Contents c;
  if (fs::exists(path)) {
    // an existing file: another attempt of this run (resumed), or a damaged one
    bool readable = false;
    try {
      Id fapl(unlocked_fapl(), H5Pclose);
      Id f(fapl.ok() ? H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl) : -1, H5Fclose);
      if (f.ok()) {
        c = read_contents(path, f);
        readable = true;
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "granmix: warning: %s\n", e.what());
    }
    if (!readable) {
      const std::string aside = path + ".damaged";
      std::error_code ec;
      fs::rename(path, aside, ec);
      if (ec) tfail(path, "cannot be read and cannot be moved aside: " + ec.message());
      std::fprintf(stderr, "granmix: warning: trajectory %s cannot be read (interrupted while writing?): moved to %s, "
                   "starting a new one\n", path.c_str(), aside.c_str());
      c = Contents{};
    } else if (c.n != s.size()) {
      tfail(path, "holds " + std::to_string(c.n) + " particles, the state to record " + std::to_string(s.size()) +
                      " (a trajectory of another run? move it away)");
    }
  }
  if (!fs::exists(path)) {
    // created complete with its constants under a temporary name, then renamed into place
    const std::string tmp = path + ".new";
    try {
      create(tmp, s);
    } catch (...) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw;
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) tfail(path, "cannot rename " + tmp + " into place: " + ec.message());
  }
  // frames at or after this state's time come from an earlier attempt: overwritten from here
  std::size_t keep = 0;
  while (keep < c.times.size() && c.times[keep] < s.time) ++keep;
  c.times.resize(keep);
  c.boxes.resize(keep);
  const hsize_t frames = keep + 1;
  {
    Id fapl(unlocked_fapl(), H5Pclose);
    Id f(fapl.ok() ? H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl) : -1, H5Fclose);
    if (!f.ok()) h5::wfail(path, "cannot open the trajectory for writing");
    const Vec3 L = s.box.lengths();
    const double edges[9] = {L.x, 0, 0, 0, L.y, 0, 0, 0, L.z};
    const long long step = s.step;
    std::vector<Vec3> vel = s.velocity;
    if (vel.empty()) vel.assign(s.size(), Vec3{});
    write_row(path, f, kPosition, H5T_NATIVE_DOUBLE, s.position.data(), frames);
    write_row(path, f, kVelocity, H5T_NATIVE_DOUBLE, vel.data(), frames);
    write_row(path, f, kEdges, H5T_NATIVE_DOUBLE, edges, frames);
    write_row(path, f, kStep, H5T_NATIVE_LLONG, &step, frames);
    // the time last: a frame counts once its time is there (the frame count is the time's)
    write_row(path, f, kTime, H5T_NATIVE_DOUBLE, &s.time, frames);
    if (H5Fflush(f, H5F_SCOPE_GLOBAL) < 0 || !f.release()) h5::wfail(path, "cannot close the trajectory");
  }
  c.times.push_back(s.time);
  c.boxes.push_back(s.box.lengths());
  times_ = std::move(c.times);
  boxes_ = std::move(c.boxes);
  n_ = s.size();
  // The XDMF lists every frame, so rewriting it at each frame would cost O(T^2) in all: it is
  // rewritten for each of the first 32 frames, then whenever the trajectory grew by a tenth
  // since the last rewrite, and by flush_xdmf().
  const std::size_t t = times_.size();
  if (t <= 32 || t < xdmf_frames_ || t >= xdmf_frames_ + xdmf_frames_ / 10) flush_xdmf();
}

void TrajectoryWriter::flush_xdmf() {
  if (times_.size() == xdmf_frames_ && xdmf_frames_ > 0) return;
  if (times_.empty()) return;
  const std::string name = fs::path(path_).filename().string();
  write_file_atomically(xdmf_path_for(path_), trajectory_xdmf_text(name, n_, times_));
  write_file_atomically(xdmf_box_path_for(path_), trajectory_box_xdmf_text(times_, boxes_));
  xdmf_frames_ = times_.size();
}

TrajectoryWriter::~TrajectoryWriter() {
  try {
    flush_xdmf();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "granmix: warning: %s\n", e.what());
  }
}

}  // namespace granmix
