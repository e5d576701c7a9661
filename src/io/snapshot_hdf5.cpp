// HDF5 snapshot reader and writer (contracts.md "Snapshot file (HDF5), version 1"), on the
// HDF5 C API. The reader accepts any chunking, compression and numeric storage type (HDF5
// converts to the native type) and ignores unknown groups and attributes.
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "granmix/snapshot.hpp"

namespace granmix {
namespace {

struct H5Id {  // closes any HDF5 identifier
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  H5Id(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  ~H5Id() { if (id >= 0 && close) close(id); }
  operator hid_t() const { return id; }
  bool ok() const { return id >= 0; }
};

void quiet_hdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error("snapshot " + path + ": " + what);
}

bool has_attr(hid_t obj, const char* name) { return H5Aexists(obj, name) > 0; }

std::string read_string_attr(const std::string& path, hid_t obj, const char* name, const std::string& field) {
  H5Id a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) fail(path, "cannot open attribute " + field);
  H5Id t(H5Aget_type(a), H5Tclose);
  if (H5Tget_class(t) != H5T_STRING) fail(path, "attribute " + field + " is not a string");
  if (H5Tis_variable_str(t) > 0) {
    H5Id mt(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mt, H5T_VARIABLE);
    H5Tset_cset(mt, H5Tget_cset(t));
    char* s = nullptr;
    if (H5Aread(a, mt, &s) < 0 || !s) fail(path, "cannot read attribute " + field);
    std::string out(s);
    H5free_memory(s);
    return out;
  }
  const std::size_t n = H5Tget_size(t);
  std::string buf(n, '\0');
  H5Id mt(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(mt, n);
  if (H5Aread(a, mt, buf.data()) < 0) fail(path, "cannot read attribute " + field);
  buf.resize(std::strlen(buf.c_str()));
  return buf;
}

std::vector<double> read_double_attr(const std::string& path, hid_t obj, const char* name, const std::string& field) {
  H5Id a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) fail(path, "missing attribute " + field);
  H5Id sp(H5Aget_space(a), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(sp);
  if (n <= 0) fail(path, "attribute " + field + " is empty");
  std::vector<double> v(static_cast<std::size_t>(n));
  if (H5Aread(a, H5T_NATIVE_DOUBLE, v.data()) < 0) fail(path, "attribute " + field + " is not numeric");
  return v;
}

template <class T>
std::vector<T> read_dataset(const std::string& path, hid_t file, const char* name, hid_t memtype, int rank,
                            hsize_t cols, std::size_t& rows) {
  if (H5Lexists(file, name, H5P_DEFAULT) <= 0) fail(path, std::string("missing field ") + name);
  H5Id d(H5Dopen2(file, name, H5P_DEFAULT), H5Dclose);
  if (!d.ok()) fail(path, std::string("cannot open field ") + name);
  H5Id sp(H5Dget_space(d), H5Sclose);
  const int r = H5Sget_simple_extent_ndims(sp);
  hsize_t dims[2] = {0, 0};
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  if (r != rank || (rank == 2 && dims[1] != cols))
    fail(path, std::string("field ") + name + " has the wrong shape (expected " +
                   (rank == 2 ? "(N," + std::to_string(cols) + ")" : std::string("(N)")) + ")");
  rows = dims[0];
  std::vector<T> v(rows * (rank == 2 ? cols : 1));
  if (!v.empty() && H5Dread(d, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    fail(path, std::string("cannot read field ") + name + " as a number array");
  return v;
}

std::vector<Vec3> to_vec3(const std::vector<double>& a) {
  std::vector<Vec3> v(a.size() / 3);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = {a[3 * i], a[3 * i + 1], a[3 * i + 2]};
  return v;
}

}  // namespace

void Snapshot::validate() const {
  const std::size_t n = position.size();
  if (radius.size() != n)
    throw std::invalid_argument("/particles/radius has " + std::to_string(radius.size()) + " entries, /particles/position " + std::to_string(n));
  if (species.size() != n)
    throw std::invalid_argument("/particles/species has " + std::to_string(species.size()) + " entries, /particles/position " + std::to_string(n));
  if (!velocity.empty() && velocity.size() != n)
    throw std::invalid_argument("/particles/velocity has " + std::to_string(velocity.size()) + " rows, /particles/position " + std::to_string(n));
  const Vec3& L = box.lengths();
  for (int k = 0; k < 3; ++k)
    if (!(L[k] > 0) || !std::isfinite(L[k])) throw std::invalid_argument("/box lengths must be finite and > 0");
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = position[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw std::invalid_argument("/particles/position has a non-finite value (particle " + std::to_string(i) + ")");
    if (!(radius[i] > 0) || !std::isfinite(radius[i]))
      throw std::invalid_argument("/particles/radius must be finite and > 0 (particle " + std::to_string(i) + ")");
    if (species[i] != 0 && species[i] != 1)
      throw std::invalid_argument("/particles/species must be 0 (A) or 1 (B) (particle " + std::to_string(i) + ")");
    if (!velocity.empty()) {
      const Vec3& v = velocity[i];
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
        throw std::invalid_argument("/particles/velocity has a non-finite value (particle " + std::to_string(i) + ")");
    }
  }
  try {
    material.validate();
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("/material: ") + e.what());
  }
}

Snapshot read_snapshot(const std::string& path) {
  quiet_hdf5();
  if (!std::filesystem::exists(path)) throw std::runtime_error("snapshot " + path + ": no such file");
  if (H5Fis_hdf5(path.c_str()) <= 0) throw std::runtime_error("snapshot " + path + ": not an HDF5 file");
  H5Id f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f.ok()) fail(path, "cannot open");
  if (!has_attr(f, "format")) fail(path, "missing attribute /format (expected \"granmix-snapshot\")");
  const std::string fmt = read_string_attr(path, f, "format", "/format");
  if (fmt != "granmix-snapshot") fail(path, "attribute /format is \"" + fmt + "\", expected \"granmix-snapshot\"");
  if (!has_attr(f, "version")) fail(path, "missing attribute /version");
  const auto ver = read_double_attr(path, f, "version", "/version");
  if (ver[0] != 1.0) fail(path, "attribute /version is " + std::to_string(ver[0]) + ", this reader knows version 1");

  Snapshot s;
  if (H5Lexists(f, "box", H5P_DEFAULT) <= 0) fail(path, "missing field /box");
  {
    H5Id g(H5Oopen(f, "box", H5P_DEFAULT), H5Oclose);
    if (!has_attr(g, "lengths")) fail(path, "missing field /box attribute lengths");
    const auto L = read_double_attr(path, g, "lengths", "/box lengths");
    if (L.size() != 3) fail(path, "/box lengths must have 3 entries");
    for (double v : L)
      if (!(v > 0) || !std::isfinite(v)) fail(path, "/box lengths must be finite and > 0");
    s.box = Box({L[0], L[1], L[2]});
  }
  if (H5Lexists(f, "particles", H5P_DEFAULT) <= 0) fail(path, "missing field /particles");
  std::size_t n = 0, nr = 0, ns = 0, nv = 0;
  s.position = to_vec3(read_dataset<double>(path, f, "/particles/position", H5T_NATIVE_DOUBLE, 2, 3, n));
  s.radius = read_dataset<double>(path, f, "/particles/radius", H5T_NATIVE_DOUBLE, 1, 1, nr);
  s.species = read_dataset<std::int32_t>(path, f, "/particles/species", H5T_NATIVE_INT32, 1, 1, ns);
  if (H5Lexists(f, "/particles/velocity", H5P_DEFAULT) > 0)
    s.velocity = to_vec3(read_dataset<double>(path, f, "/particles/velocity", H5T_NATIVE_DOUBLE, 2, 3, nv));
  if (H5Lexists(f, "material", H5P_DEFAULT) > 0) {
    H5Id g(H5Oopen(f, "material", H5P_DEFAULT), H5Oclose);
    auto get = [&](const char* a, double& dst) {
      if (has_attr(g, a)) dst = read_double_attr(path, g, a, std::string("/material ") + a)[0];
    };
    get("density", s.material.density);
    get("stiffness", s.material.stiffness);
    get("viscosity", s.material.viscosity);
    get("background_viscosity", s.material.background_viscosity);
  }
  if (H5Lexists(f, "state", H5P_DEFAULT) > 0) {
    H5Id g(H5Oopen(f, "state", H5P_DEFAULT), H5Oclose);
    if (has_attr(g, "time")) s.time = read_double_attr(path, g, "time", "/state time")[0];
    if (has_attr(g, "step")) s.step = std::int64_t(read_double_attr(path, g, "step", "/state step")[0]);
    if (has_attr(g, "stage")) s.stage = read_string_attr(path, g, "stage", "/state stage");
  }
  try {
    s.validate();
  } catch (const std::exception& e) {
    fail(path, e.what());
  }
  // wrap coordinates outside [0, L)
  for (auto& p : s.position) p = s.box.wrap(p);
  return s;
}

namespace {
void write_attr_double(hid_t obj, const char* name, const double* v, hsize_t n) {
  H5Id sp(n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr), H5Sclose);
  H5Id a(H5Acreate2(obj, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.ok() || H5Awrite(a, H5T_NATIVE_DOUBLE, v) < 0) throw std::runtime_error(std::string("cannot write attribute ") + name);
}
void write_attr_int(hid_t obj, const char* name, long long v) {
  H5Id sp(H5Screate(H5S_SCALAR), H5Sclose);
  H5Id a(H5Acreate2(obj, name, H5T_STD_I64LE, sp, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.ok() || H5Awrite(a, H5T_NATIVE_LLONG, &v) < 0) throw std::runtime_error(std::string("cannot write attribute ") + name);
}
void write_attr_string(hid_t obj, const char* name, const std::string& s) {
  H5Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t, H5T_VARIABLE);
  H5Tset_cset(t, H5T_CSET_UTF8);
  H5Id sp(H5Screate(H5S_SCALAR), H5Sclose);
  H5Id a(H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const char* p = s.c_str();
  if (!a.ok() || H5Awrite(a, t, &p) < 0) throw std::runtime_error(std::string("cannot write attribute ") + name);
}
void write_dataset(hid_t file, const char* name, hid_t filetype, hid_t memtype, const void* data, hsize_t rows,
                   hsize_t cols) {
  const hsize_t dims[2] = {rows, cols};
  H5Id sp(H5Screate_simple(cols ? 2 : 1, dims, nullptr), H5Sclose);
  H5Id d(H5Dcreate2(file, name, filetype, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (!d.ok() || (rows > 0 && H5Dwrite(d, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0))
    throw std::runtime_error(std::string("cannot write dataset ") + name);
}
}  // namespace

void write_snapshot(const std::string& path, const Snapshot& s) {
  s.validate();
  quiet_hdf5();
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  try {
    {
      H5Id f(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
      if (!f.ok()) throw std::runtime_error("cannot create " + tmp);
      write_attr_string(f, "format", "granmix-snapshot");
      write_attr_int(f, "version", 1);
      {
        H5Id g(H5Gcreate2(f, "box", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
        const Vec3 L = s.box.lengths();
        const double l[3] = {L.x, L.y, L.z};
        write_attr_double(g, "lengths", l, 3);
      }
      {
        H5Id g(H5Gcreate2(f, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
      }
      const hsize_t n = s.size();
      write_dataset(f, "/particles/position", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, s.position.data(), n, 3);
      write_dataset(f, "/particles/radius", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, s.radius.data(), n, 0);
      write_dataset(f, "/particles/species", H5T_STD_I32LE, H5T_NATIVE_INT32, s.species.data(), n, 0);
      if (!s.velocity.empty())
        write_dataset(f, "/particles/velocity", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, s.velocity.data(), n, 3);
      {
        H5Id g(H5Gcreate2(f, "material", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
        write_attr_double(g, "density", &s.material.density, 1);
        write_attr_double(g, "stiffness", &s.material.stiffness, 1);
        write_attr_double(g, "viscosity", &s.material.viscosity, 1);
        write_attr_double(g, "background_viscosity", &s.material.background_viscosity, 1);
      }
      {
        H5Id g(H5Gcreate2(f, "state", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
        write_attr_double(g, "time", &s.time, 1);
        write_attr_int(g, "step", s.step);
        write_attr_string(g, "stage", s.stage);
        for (const auto& [k, v] : s.attributes) write_attr_double(g, k.c_str(), &v, 1);
      }
    }
    std::filesystem::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

}  // namespace granmix
