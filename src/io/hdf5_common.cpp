// HDF5 helpers shared by the snapshot and trajectory writers (src/io/hdf5_common.hpp).
#include "hdf5_common.hpp"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include "granmix/version.hpp"

namespace granmix::h5 {

void quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

std::string reason() {
  std::string desc;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD,
           [](unsigned n, const H5E_error2_t* e, void* out) -> herr_t {
             if (n == 0 && e && e->desc) *static_cast<std::string*>(out) = e->desc;
             return 0;
           },
           &desc);
  H5Eclear2(H5E_DEFAULT);
  return desc.empty() ? desc : " (HDF5: " + desc + ")";
}

void wfail(const std::string& path, const std::string& what) {
  throw std::runtime_error("cannot write " + path + ": " + what + reason());
}

void attr_double(const std::string& path, hid_t obj, const char* name, const double* v, hsize_t n) {
  Id sp(n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr), H5Sclose);
  Id a(sp.ok() ? H5Acreate2(obj, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT) : -1, H5Aclose);
  if (!a.ok() || H5Awrite(a, H5T_NATIVE_DOUBLE, v) < 0 || !a.release()) wfail(path, std::string("attribute ") + name);
}

void attr_int(const std::string& path, hid_t obj, const char* name, long long v) {
  Id sp(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(sp.ok() ? H5Acreate2(obj, name, H5T_STD_I64LE, sp, H5P_DEFAULT, H5P_DEFAULT) : -1, H5Aclose);
  if (!a.ok() || H5Awrite(a, H5T_NATIVE_LLONG, &v) < 0 || !a.release()) wfail(path, std::string("attribute ") + name);
}

void attr_ints(const std::string& path, hid_t obj, const char* name, const std::vector<int>& v) {
  const hsize_t n = v.size();
  Id sp(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Id a(sp.ok() ? H5Acreate2(obj, name, H5T_STD_I32LE, sp, H5P_DEFAULT, H5P_DEFAULT) : -1, H5Aclose);
  if (!a.ok() || H5Awrite(a, H5T_NATIVE_INT, v.data()) < 0 || !a.release()) wfail(path, std::string("attribute ") + name);
}

namespace {
hid_t fixed_string_type(std::size_t size) {
  const hid_t t = H5Tcopy(H5T_C_S1);
  if (t < 0) return t;
  if (H5Tset_size(t, size) < 0 || H5Tset_strpad(t, H5T_STR_NULLTERM) < 0 || H5Tset_cset(t, H5T_CSET_ASCII) < 0) {
    H5Tclose(t);
    return -1;
  }
  return t;
}
}  // namespace

void attr_string(const std::string& path, hid_t obj, const char* name, const std::string& s) {
  Id t(fixed_string_type(s.size() + 1), H5Tclose);
  Id sp(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(t.ok() && sp.ok() ? H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT) : -1, H5Aclose);
  if (!a.ok() || H5Awrite(a, t, s.c_str()) < 0 || !a.release()) wfail(path, std::string("attribute ") + name);
}

void attr_strings(const std::string& path, hid_t obj, const char* name, const std::vector<std::string>& s) {
  std::size_t w = 1;
  for (const auto& x : s) w = std::max(w, x.size() + 1);
  std::string buf(w * s.size(), '\0');
  for (std::size_t k = 0; k < s.size(); ++k) buf.replace(k * w, s[k].size(), s[k]);
  const hsize_t n = s.size();
  Id t(fixed_string_type(w), H5Tclose);
  Id sp(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Id a(t.ok() && sp.ok() ? H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT) : -1, H5Aclose);
  if (!a.ok() || H5Awrite(a, t, buf.data()) < 0 || !a.release()) wfail(path, std::string("attribute ") + name);
}

void attr_unit(const std::string& path, hid_t obj, const char* unit) {
  Id t(H5Tcopy(H5T_C_S1), H5Tclose);
  if (!t.ok() || H5Tset_size(t, H5T_VARIABLE) < 0 || H5Tset_cset(t, H5T_CSET_UTF8) < 0) wfail(path, "attribute unit");
  Id sp(H5Screate(H5S_SCALAR), H5Sclose);
  Id a(sp.ok() ? H5Acreate2(obj, "unit", t, sp, H5P_DEFAULT, H5P_DEFAULT) : -1, H5Aclose);
  const char* v = unit;
  if (!a.ok() || H5Awrite(a, t, &v) < 0 || !a.release()) wfail(path, "attribute unit");
}

hid_t make_group(const std::string& path, hid_t loc, const char* name) {
  const hid_t g = H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) wfail(path, std::string("group ") + name);
  return g;
}

void close_group(const std::string& path, Id& g, const char* name) {
  if (!g.release()) wfail(path, std::string("group ") + name);
}

void dataset(const std::string& path, hid_t loc, const char* name, hid_t filetype, hid_t memtype, const void* data,
             const std::vector<hsize_t>& dims, const char* unit) {
  hsize_t count = 1;
  for (hsize_t d : dims) count *= d;
  Id sp(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Id d(sp.ok() ? H5Dcreate2(loc, name, filetype, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT) : -1, H5Dclose);
  if (!d.ok() || (count > 0 && H5Dwrite(d, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0))
    wfail(path, std::string("dataset ") + name);
  if (unit) attr_unit(path, d, unit);
  if (!d.release()) wfail(path, std::string("dataset ") + name);
}

void write_h5md_group(const std::string& path, hid_t file, int granmix_module_version) {
  Id h(make_group(path, file, "h5md"), H5Gclose);
  attr_ints(path, h, "version", {1, 1});
  {
    Id a(make_group(path, h, "author"), H5Gclose);
    const char* user = std::getenv("USER");
    if (!user || !*user) user = std::getenv("LOGNAME");
    attr_string(path, a, "name", user && *user ? user : "unknown");
    close_group(path, a, "/h5md/author");
  }
  {
    Id c(make_group(path, h, "creator"), H5Gclose);
    attr_string(path, c, "name", "granmix");
    attr_string(path, c, "version", version());
    close_group(path, c, "/h5md/creator");
  }
  {
    Id m(make_group(path, h, "modules"), H5Gclose);
    {
      Id u(make_group(path, m, "units"), H5Gclose);
      attr_ints(path, u, "version", {1, 0});
      attr_string(path, u, "system", "SI");
      close_group(path, u, "/h5md/modules/units");
    }
    {
      Id g(make_group(path, m, "granmix"), H5Gclose);
      attr_ints(path, g, "version", {granmix_module_version, 0});
      close_group(path, g, "/h5md/modules/granmix");
    }
    close_group(path, m, "/h5md/modules");
  }
  close_group(path, h, "/h5md");
}

void write_particle_constants(const std::string& path, hid_t particles, const std::vector<double>& radius,
                              const std::vector<std::int32_t>& species) {
  const hsize_t n = radius.size();
  {
    Id b(make_group(path, particles, "box"), H5Gclose);
    Id sp(H5Screate(H5S_SCALAR), H5Sclose);
    Id a(sp.ok() ? H5Acreate2(b, "dimension", H5T_STD_I32LE, sp, H5P_DEFAULT, H5P_DEFAULT) : -1, H5Aclose);
    const int three = 3;
    if (!a.ok() || H5Awrite(a, H5T_NATIVE_INT, &three) < 0 || !a.release()) wfail(path, "attribute box dimension");
    attr_strings(path, b, "boundary", {"periodic", "periodic", "periodic"});
    close_group(path, b, "box");
  }
  dataset(path, particles, "radius", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, radius.data(), {n}, "m");
  dataset(path, particles, "species", H5T_STD_I32LE, H5T_NATIVE_INT32, species.data(), {n});
  std::vector<long long> id(n);
  for (hsize_t i = 0; i < n; ++i) id[i] = static_cast<long long>(i);
  dataset(path, particles, "id", H5T_STD_I64LE, H5T_NATIVE_LLONG, id.data(), {n});
}

}  // namespace granmix::h5
