// Corrupted and hostile snapshot files: each must give std::runtime_error naming the file,
// never a crash, another exception or a huge allocation. Every read runs in a forked child
// (so that one crash is reported as the case that crashed) with its address space limited
// where no sanitizer is in the way. Files are made here with the HDF5 C API: wrong types of
// /format, declared extents far beyond the file, missing and mismatched datasets, truncated
// files, compressed chunks that decode to the wrong size, and 300 random multi-bit flips (fixed seed) of a valid small snapshot. Old files with
// variable-length string attributes still read.
#include <gtest/gtest.h>
#if __has_include(<hdf5.h>)
#include <hdf5.h>
#else
#include <hdf5/serial/hdf5.h>
#endif
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "support/temp_dir.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/snapshot.hpp"

using namespace granmix;
namespace fs = std::filesystem;

#if defined(__SANITIZE_ADDRESS__)
#define GRANMIX_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GRANMIX_TEST_ASAN 1
#endif
#endif

namespace {

using TempDir = granmix::testing::TestDir;

std::vector<char> slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
void spit(const std::string& p, const std::vector<char>& b) {
  std::ofstream(p, std::ios::binary).write(b.data(), std::streamsize(b.size()));
}

enum Outcome { kRefused = 0, kAccepted = 1, kOtherException = 2, kRefusedWithoutName = 3 };
std::string describe(int r) {
  switch (r) {
    case kRefused: return "refused";
    case kAccepted: return "accepted";
    case kOtherException: return "an exception other than std::runtime_error";
    case kRefusedWithoutName: return "refused without naming the file";
    default: return r >= 100 ? "killed by signal " + std::to_string(r - 100) : "exit " + std::to_string(r);
  }
}

// read_snapshot(path) in a child: the Outcome, or 100 + signal.
int read_in_child(const std::string& path) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::alarm(30);  // a hang becomes SIGALRM (14)
#ifndef GRANMIX_TEST_ASAN
    const rlimit as{rlim_t(1) << 30, rlim_t(1) << 30};  // 1 GiB: a huge allocation fails
    ::setrlimit(RLIMIT_AS, &as);
#endif
    int rc = kAccepted;
    try {
      read_snapshot(path);
    } catch (const std::runtime_error& e) {
      rc = std::strstr(e.what(), path.c_str()) ? kRefused : kRefusedWithoutName;
    } catch (...) {
      rc = kOtherException;
    }
    ::_exit(rc);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 100 + WTERMSIG(status);
}

// ---- pieces of a file, with the C API ---------------------------------------------------
void attr_vlen_string(hid_t obj, const char* name, const std::string& v) {
  const hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, H5T_VARIABLE);
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  const char* p = v.c_str();
  H5Awrite(a, t, &p);
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
}
void attr_doubles(hid_t obj, const char* name, std::vector<double> v, hid_t ftype = H5T_IEEE_F64LE) {
  const hsize_t n = v.size();
  const hid_t sp = n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  const hid_t a = H5Acreate2(obj, name, ftype, sp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, v.data());
  H5Aclose(a);
  H5Sclose(sp);
}
void dataset(hid_t f, const char* name, const std::vector<double>& data, hsize_t rows, hsize_t cols,
             hid_t ftype = H5T_IEEE_F64LE) {
  const hsize_t dims[2] = {rows, cols};
  const hid_t sp = H5Screate_simple(cols ? 2 : 1, dims, nullptr);
  const hid_t d = H5Dcreate2(f, name, ftype, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (rows) H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  H5Dclose(d);
  H5Sclose(sp);
}
// A chunked dataset that declares `rows` rows and stores none (so the file stays tiny).
void huge_dataset(hid_t f, const char* name, hsize_t rows, hsize_t cols, hsize_t chunk_rows = 1024) {
  const hsize_t dims[2] = {rows, cols}, chunk[2] = {chunk_rows, cols ? cols : 1};
  const int rank = cols ? 2 : 1;
  const hid_t sp = H5Screate_simple(rank, dims, nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, rank, chunk);
  const hid_t d = H5Dcreate2(f, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Sclose(sp);
}

// A deflate-compressed /particles/position of `rows` x 3 doubles in one chunk, whose stored
// chunk is `raw` (written as is: a zlib stream of the wrong length, or not one at all).
// `fletcher` adds the Fletcher-32 checksum filter instead.
void raw_chunk_position(hid_t f, hsize_t rows, const std::vector<unsigned char>& raw, bool fletcher = false) {
  const hsize_t dims[2] = {rows, 3};
  const hid_t sp = H5Screate_simple(2, dims, nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 2, dims);
  if (fletcher) H5Pset_fletcher32(dcpl); else H5Pset_deflate(dcpl, 6);
  const hid_t d = H5Dcreate2(f, "/particles/position", H5T_IEEE_F64LE, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  const hsize_t at[2] = {0, 0};
  H5Dwrite_chunk(d, H5P_DEFAULT, 0, at, raw.size(), raw.data());
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Sclose(sp);
}
// `n` bytes of doubles 1e-3, compressed by zlib.
std::vector<unsigned char> zlib_of(std::size_t n) {
  std::vector<double> v(n / 8 + 1, 1e-3);
  uLongf len = compressBound(n);
  std::vector<unsigned char> out(len);
  compress2(out.data(), &len, reinterpret_cast<const Bytef*>(v.data()), n, 6);
  out.resize(len);
  return out;
}

// An enumerated attribute as h5py stores a bool (int8 base, FALSE = 0, TRUE = 1).
void attr_bool(hid_t obj, const char* name) {
  const hid_t t = H5Tenum_create(H5T_STD_I8LE);
  signed char v = 0;
  H5Tenum_insert(t, "FALSE", &v);
  v = 1;
  H5Tenum_insert(t, "TRUE", &v);
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, t, &v);
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
}
// A compound attribute (h5py's complex number).
void attr_complex(hid_t obj, const char* name) {
  const hid_t t = H5Tcreate(H5T_COMPOUND, 16);
  H5Tinsert(t, "r", 0, H5T_IEEE_F64LE);
  H5Tinsert(t, "i", 8, H5T_IEEE_F64LE);
  const hid_t sp = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
  const double v[2] = {1, 2};
  H5Awrite(a, t, v);
  H5Aclose(a);
  H5Sclose(sp);
  H5Tclose(t);
}

// A valid file, old style (variable-length strings), with one part replaced by `change`.
struct Parts {
  std::function<void(hid_t)> format = [](hid_t f) { attr_vlen_string(f, "format", "granmix-snapshot"); };
  std::function<void(hid_t)> box = [](hid_t f) {
    const hid_t g = H5Gcreate2(f, "box", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    attr_doubles(g, "lengths", {1e-2, 1e-2, 1e-2});
    H5Gclose(g);
  };
  std::function<void(hid_t)> position = [](hid_t f) { dataset(f, "/particles/position", {1e-3, 1e-3, 1e-3, 5e-3, 5e-3, 5e-3}, 2, 3); };
  std::function<void(hid_t)> radius = [](hid_t f) { dataset(f, "/particles/radius", {1e-3, 5e-4}, 2, 0); };
  std::function<void(hid_t)> species = [](hid_t f) { dataset(f, "/particles/species", {0, 1}, 2, 0, H5T_STD_I32LE); };
  std::function<void(hid_t)> extra = [](hid_t) {};
  void write(const std::string& path) const {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    format(f);
    attr_doubles(f, "version", {1}, H5T_STD_I64LE);
    box(f);
    H5Gclose(H5Gcreate2(f, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    position(f);
    radius(f);
    species(f);
    extra(f);
    ASSERT_GE(H5Fclose(f), 0);
  }
};

struct Case {
  const char* name;
  std::function<void(Parts&)> change;
};

}  // namespace

// Old files (variable-length /format and /state stage, as granmix wrote them before and as
// h5py writes by default) still read, with the stage intact.
TEST(SnapshotCorrupt, OldVariableLengthStringsStillRead) {
  TempDir d;
  Parts p;
  p.extra = [](hid_t f) {
    const hid_t g = H5Gcreate2(f, "state", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    attr_vlen_string(g, "stage", "relaxed nu=0.80");
    attr_doubles(g, "time", {2.5});
    attr_doubles(g, "step", {7}, H5T_STD_I64LE);
    H5Gclose(g);
  };
  p.write(d.file("old.h5"));
  const Snapshot s = read_snapshot(d.file("old.h5"));
  EXPECT_EQ(s.size(), 2u);
  EXPECT_EQ(s.stage, "relaxed nu=0.80");
  EXPECT_EQ(s.step, 7);
  EXPECT_EQ(s.time, 2.5);
}

// What granmix writes now: fixed-length strings, read back by this reader.
TEST(SnapshotCorrupt, NewFilesUseFixedLengthStrings) {
  TempDir d;
  Snapshot s;
  s.box = Box({1, 1, 1});
  s.position = {{0.1, 0.2, 0.3}};
  s.radius = {0.05};
  s.species = {0};
  s.stage = "";
  write_snapshot(d.file("new.h5"), s);
  const hid_t f = H5Fopen(d.file("new.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t a = H5Aopen(f, "format", H5P_DEFAULT);
  const hid_t t = H5Aget_type(a);
  EXPECT_EQ(H5Tget_class(t), H5T_STRING);
  EXPECT_EQ(H5Tis_variable_str(t), 0);
  H5Tclose(t);
  H5Aclose(a);
  H5Fclose(f);
  EXPECT_EQ(read_snapshot(d.file("new.h5")).stage, "");
}

class CorruptSnapshot : public ::testing::TestWithParam<Case> {};

// An unrelated bool attribute (an h5py enum) on the root group does not stop the read: the
// enumerated-type check of the attribute messages accepts well-formed enums.
TEST(SnapshotCorrupt, UnrelatedBoolAttributeStillReads) {
  TempDir d;
  Parts p;
  p.extra = [](hid_t f) { attr_bool(f, "checked"); };
  const std::string path = d.file("bool.h5");
  p.write(path);
  EXPECT_EQ(read_snapshot(path).size(), 2u);
}

TEST_P(CorruptSnapshot, IsRefusedNeverCrashes) {
  TempDir d;
  Parts p;
  GetParam().change(p);
  const std::string path = d.file("bad.h5");
  p.write(path);
  const int r = read_in_child(path);
  EXPECT_EQ(r, kRefused) << GetParam().name << ": " << describe(r);
}

INSTANTIATE_TEST_SUITE_P(
    SnapshotCorrupt, CorruptSnapshot,
    ::testing::Values(
        Case{"format_integer", [](Parts& p) { p.format = [](hid_t f) { attr_doubles(f, "format", {1}, H5T_STD_I32LE); }; }},
        Case{"format_double_array", [](Parts& p) { p.format = [](hid_t f) { attr_doubles(f, "format", {1, 2, 3}); }; }},
        Case{"format_two_vlen_strings",
             [](Parts& p) {
               p.format = [](hid_t f) {
                 const hid_t t = H5Tcopy(H5T_C_S1);
                 H5Tset_size(t, H5T_VARIABLE);
                 const hsize_t n = 2;
                 const hid_t sp = H5Screate_simple(1, &n, nullptr);
                 const hid_t a = H5Acreate2(f, "format", t, sp, H5P_DEFAULT, H5P_DEFAULT);
                 const char* v[2] = {"granmix-snapshot", "granmix-snapshot"};
                 H5Awrite(a, t, v);
                 H5Aclose(a);
                 H5Sclose(sp);
                 H5Tclose(t);
               };
             }},
        Case{"format_fixed_string_array",
             [](Parts& p) {
               p.format = [](hid_t f) {
                 const hid_t t = H5Tcopy(H5T_C_S1);
                 H5Tset_size(t, 17);
                 const hsize_t n = 3;
                 const hid_t sp = H5Screate_simple(1, &n, nullptr);
                 const hid_t a = H5Acreate2(f, "format", t, sp, H5P_DEFAULT, H5P_DEFAULT);
                 const char v[3 * 17] = "granmix-snapshot";
                 H5Awrite(a, t, v);
                 H5Aclose(a);
                 H5Sclose(sp);
                 H5Tclose(t);
               };
             }},
        Case{"format_empty_dataspace",
             [](Parts& p) {
               p.format = [](hid_t f) {
                 const hid_t t = H5Tcopy(H5T_C_S1);
                 H5Tset_size(t, H5T_VARIABLE);
                 const hid_t sp = H5Screate(H5S_NULL);
                 H5Aclose(H5Acreate2(f, "format", t, sp, H5P_DEFAULT, H5P_DEFAULT));
                 H5Sclose(sp);
                 H5Tclose(t);
               };
             }},
        Case{"format_is_a_dataset", [](Parts& p) { p.format = [](hid_t f) { dataset(f, "format", {1}, 1, 0); }; }},
        Case{"box_lengths_string", [](Parts& p) {
               p.box = [](hid_t f) {
                 const hid_t g = H5Gcreate2(f, "box", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
                 attr_vlen_string(g, "lengths", "1 1 1");
                 H5Gclose(g);
               };
             }},
        Case{"box_is_a_dataset", [](Parts& p) { p.box = [](hid_t f) { dataset(f, "box", {1, 1, 1}, 3, 0); }; }},
        Case{"huge_position_extent", [](Parts& p) { p.position = [](hid_t f) { huge_dataset(f, "/particles/position", hsize_t(1) << 34, 3); }; }},
        Case{"huge_position_and_radius",
             [](Parts& p) {
               p.position = [](hid_t f) { huge_dataset(f, "/particles/position", hsize_t(1) << 28, 3); };
               p.radius = [](hid_t f) { huge_dataset(f, "/particles/radius", hsize_t(1) << 28, 0); };
               p.species = [](hid_t f) { huge_dataset(f, "/particles/species", hsize_t(1) << 28, 0); };
             }},
        Case{"huge_radius_extent", [](Parts& p) { p.radius = [](hid_t f) { huge_dataset(f, "/particles/radius", hsize_t(1) << 40, 0); }; }},
        Case{"huge_velocity_extent", [](Parts& p) { p.extra = [](hid_t f) { huge_dataset(f, "/particles/velocity", hsize_t(1) << 33, 3); }; }},
        Case{"huge_chunks", [](Parts& p) { p.position = [](hid_t f) { huge_dataset(f, "/particles/position", 2, 3, hsize_t(1) << 28); }; }},
        Case{"chunk_inflates_short",  // 2 x 3 doubles declared, 12 bytes stored (fuzz finding)
             [](Parts& p) { p.position = [](hid_t f) { raw_chunk_position(f, 2, zlib_of(12)); }; }},
        Case{"chunk_inflates_long", [](Parts& p) { p.position = [](hid_t f) { raw_chunk_position(f, 2, zlib_of(480)); }; }},
        Case{"chunk_not_zlib",
             [](Parts& p) { p.position = [](hid_t f) { raw_chunk_position(f, 2, std::vector<unsigned char>(20, 0x5a)); }; }},
        Case{"chunk_fletcher32",  // a filter the reader does not read
             [](Parts& p) { p.position = [](hid_t f) { raw_chunk_position(f, 2, std::vector<unsigned char>(52, 0), true); }; }},
        Case{"root_complex_attribute",  // libhdf5 decodes it on H5Aexists; granmix reads no compound
             [](Parts& p) { p.extra = [](hid_t f) { attr_complex(f, "z"); }; }},
        Case{"missing_position", [](Parts& p) { p.position = [](hid_t) {}; }},
        Case{"missing_radius", [](Parts& p) { p.radius = [](hid_t) {}; }},
        Case{"missing_species", [](Parts& p) { p.species = [](hid_t) {}; }},
        Case{"position_is_a_group",
             [](Parts& p) { p.position = [](hid_t f) { H5Gclose(H5Gcreate2(f, "/particles/position", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT)); }; }},
        Case{"radius_longer", [](Parts& p) { p.radius = [](hid_t f) { dataset(f, "/particles/radius", {1e-3, 1e-3, 1e-3}, 3, 0); }; }},
        Case{"species_shorter", [](Parts& p) { p.species = [](hid_t f) { dataset(f, "/particles/species", {0}, 1, 0, H5T_STD_I32LE); }; }},
        Case{"velocity_longer", [](Parts& p) { p.extra = [](hid_t f) { dataset(f, "/particles/velocity", std::vector<double>(9, 0.0), 3, 3); }; }},
        Case{"radius_rank2", [](Parts& p) { p.radius = [](hid_t f) { dataset(f, "/particles/radius", {1e-3, 1e-3}, 2, 1); }; }},
        Case{"species_strings",
             [](Parts& p) {
               p.species = [](hid_t f) {
                 const hid_t t = H5Tcopy(H5T_C_S1);
                 H5Tset_size(t, 4);
                 const hsize_t n = 2;
                 const hid_t sp = H5Screate_simple(1, &n, nullptr);
                 const hid_t d = H5Dcreate2(f, "/particles/species", t, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
                 H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, "0\0\0\0001\0\0");
                 H5Dclose(d);
                 H5Sclose(sp);
                 H5Tclose(t);
               };
             }},
        Case{"radius_odd_number_type",  // a 16-byte integer: not one of the standard types
             [](Parts& p) {
               p.radius = [](hid_t f) {
                 const hid_t t = H5Tcopy(H5T_STD_I64LE);
                 H5Tset_size(t, 16);
                 dataset(f, "/particles/radius", {1e-3, 5e-4}, 2, 0, t);
                 H5Tclose(t);
               };
             }},
        Case{"scalar_position",
             [](Parts& p) {
               p.position = [](hid_t f) {
                 const hid_t sp = H5Screate(H5S_SCALAR);
                 const double v = 1;
                 const hid_t d = H5Dcreate2(f, "/particles/position", H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
                 H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, &v);
                 H5Dclose(d);
                 H5Sclose(sp);
               };
             }},
        Case{"state_stage_number",
             [](Parts& p) {
               p.extra = [](hid_t f) {
                 const hid_t g = H5Gcreate2(f, "state", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
                 attr_doubles(g, "stage", {1});
                 H5Gclose(g);
               };
             }},
        Case{"state_step_huge",
             [](Parts& p) {
               p.extra = [](hid_t f) {
                 const hid_t g = H5Gcreate2(f, "state", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
                 attr_doubles(g, "step", {1e300});
                 H5Gclose(g);
               };
             }},
        Case{"state_time_array",
             [](Parts& p) {
               p.extra = [](hid_t f) {
                 const hid_t g = H5Gcreate2(f, "state", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
                 attr_doubles(g, "time", {1, 2});
                 H5Gclose(g);
               };
             }},
        Case{"material_density_array",
             [](Parts& p) {
               p.extra = [](hid_t f) {
                 const hid_t g = H5Gcreate2(f, "material", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
                 attr_doubles(g, "density", {1, 2, 3, 4});
                 H5Gclose(g);
               };
             }}),
    [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

// A valid file cut short anywhere is refused.
TEST(SnapshotCorrupt, TruncatedFilesAreRefused) {
  TempDir d;
  Snapshot s;
  s.box = Box({1, 1, 1});
  for (int i = 0; i < 20; ++i) {
    s.position.push_back({0.04 * i, 0.5, 0.5});
    s.radius.push_back(0.01);
    s.species.push_back(i % 2);
    s.velocity.push_back({1, 0, 0});
  }
  s.stage = "truncate me";
  write_snapshot(d.file("whole.h5"), s);
  const std::vector<char> whole = slurp(d.file("whole.h5"));
  for (std::size_t cut : {std::size_t(0), std::size_t(4), std::size_t(8), std::size_t(96), whole.size() / 4,
                          whole.size() / 2, whole.size() - 64, whole.size() - 1}) {
    const std::string p = d.file("cut.h5");
    spit(p, std::vector<char>(whole.begin(), whole.begin() + std::ptrdiff_t(cut)));
    const int r = read_in_child(p);
    EXPECT_EQ(r, kRefused) << "cut at " << cut << " of " << whole.size() << ": " << describe(r);
  }
}

// 300 copies of a valid small snapshot (old and new string forms), each with 1 to 16 random
// bits flipped (fixed seed): each is refused or (a flip in the data that leaves it valid)
// read, never a crash or another exception.
TEST(SnapshotCorrupt, RandomBitFlipsNeverCrash) {
  TempDir d;
  Parts old_style;
  old_style.extra = [](hid_t f) {
    const hid_t g = H5Gcreate2(f, "state", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    attr_vlen_string(g, "stage", "relaxed");
    H5Gclose(g);
  };
  old_style.write(d.file("old.h5"));
  Snapshot s;
  s.box = Box({1, 1, 1});
  for (int i = 0; i < 6; ++i) {
    s.position.push_back({0.1 * i, 0.5, 0.5});
    s.radius.push_back(0.02);
    s.species.push_back(i % 2);
    s.velocity.push_back({1, 0, 0});
  }
  s.stage = "relaxed";
  s.attributes["certificate_residual"] = 1e-9;
  write_snapshot(d.file("new.h5"), s);
  const std::vector<char> files[2] = {slurp(d.file("old.h5")), slurp(d.file("new.h5"))};
  std::mt19937_64 rng(20261216);
  int refused = 0, accepted = 0;
  for (int k = 0; k < 300; ++k) {
    std::vector<char> b = files[k % 2];
    const int flips = 1 + int(rng() % 16);
    for (int j = 0; j < flips; ++j) b[rng() % b.size()] ^= char(1u << (rng() % 8));
    const std::string p = d.file("flip.h5");
    spit(p, b);
    const int r = read_in_child(p);
    if (r == kRefused) ++refused;
    else if (r == kAccepted) ++accepted;
    else {
      ADD_FAILURE() << "flip " << k << ": " << describe(r);
      spit(d.path.parent_path() / ("granmix_flip_failure_" + std::to_string(k) + ".h5"), b);
    }
  }
  RecordProperty("refused", refused);
  RecordProperty("accepted", accepted);
  EXPECT_GT(refused, 0);
}
