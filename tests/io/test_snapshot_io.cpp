// Snapshot files (docs/format.md "Snapshot file"): round trip, the written file's H5MD layout
// (version 2), a committed version-1 file read, refusal of bad data on write, malformed
// version-1 files written here with the HDF5 C API (refused with an error that names the field,
// nothing written by the CLI), and files from other tools with other storage (chunked + gzip,
// float32, int64, fixed-length strings, extra groups) accepted.
#include <gtest/gtest.h>
#if __has_include(<hdf5.h>)
#include <hdf5.h>
#else
#include <hdf5/serial/hdf5.h>  // Debian's serial HDF5 (tests/CMakeLists.txt adds no HDF5 include dir)
#endif
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "support/temp_dir.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/snapshot.hpp"

using namespace granmix;

namespace {
Snapshot small() {
  Snapshot s;
  s.box = Box({1e-2, 2e-2, 3e-2});
  s.position = {{1e-3, 2e-3, 3e-3}, {5e-3, 6e-3, 7e-3}};
  s.radius = {1e-3, 5e-4};
  s.species = {0, 1};
  s.velocity = {{1, 2, 3}, {-1, -2, -3}};
  s.time = 1.5;
  s.step = 42;
  s.stage = "test";
  return s;
}

/// A fresh directory per test under the temp dir, removed at the end.
using TempDir = granmix::testing::TestDir;
std::string tmpfile(const std::string& name) { return (std::filesystem::temp_directory_path() / name).string(); }

// ---------------------------------------------------------------------------------------------
// A raw snapshot file written with the HDF5 C API, field by field, so that a test can leave a
// field out, change its type, shape or storage, or put a bad value in.
struct RawFile {
  std::string format = "granmix-snapshot";
  bool format_present = true;
  bool format_fixed_length = false;  // h5py writes variable-length by default; others fixed
  bool version_present = true;
  double version = 1;
  hid_t version_type = H5T_STD_I64LE;
  bool box_present = true;
  std::vector<double> lengths = {1e-2, 1e-2, 1e-2};
  bool particles_group = true;
  // datasets: empty optional means "absent"
  bool position_present = true, radius_present = true, species_present = true, velocity_present = false;
  std::vector<double> position = {1e-3, 1e-3, 1e-3, 5e-3, 5e-3, 5e-3, 8e-3, 2e-3, 9e-3};
  hsize_t position_cols = 3;
  std::vector<double> radius = {1e-3, 1e-3, 5e-4};
  std::vector<long long> species = {0, 0, 1};
  std::vector<double> velocity;
  hid_t position_type = H5T_IEEE_F64LE;  // file type
  hid_t radius_type = H5T_IEEE_F64LE;
  hid_t species_type = H5T_STD_I32LE;
  bool chunked_gzip = false;
  bool extras = false;  // unknown groups, datasets and attributes
  std::vector<std::pair<std::string, double>> material;

  void write(const std::string& path) const {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    if (format_present) string_attr(f, "format", format, format_fixed_length);
    if (version_present) {
      const hid_t sp = H5Screate(H5S_SCALAR);
      const hid_t a = H5Acreate2(f, "version", version_type, sp, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(a, H5T_NATIVE_DOUBLE, &version);
      H5Aclose(a);
      H5Sclose(sp);
    }
    if (box_present) {
      const hid_t g = H5Gcreate2(f, "box", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      const hsize_t n = lengths.size();
      const hid_t sp = H5Screate_simple(1, &n, nullptr);
      const hid_t a = H5Acreate2(g, "lengths", H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(a, H5T_NATIVE_DOUBLE, lengths.data());
      H5Aclose(a);
      H5Sclose(sp);
      H5Gclose(g);
    }
    if (particles_group) {
      const hid_t g = H5Gcreate2(f, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      H5Gclose(g);
    }
    if (position_present) dataset(f, "/particles/position", position_type, H5T_NATIVE_DOUBLE, position.data(),
                                  position_cols ? position.size() / position_cols : position.size(), position_cols);
    if (radius_present) dataset(f, "/particles/radius", radius_type, H5T_NATIVE_DOUBLE, radius.data(), radius.size(), 0);
    if (species_present)
      dataset(f, "/particles/species", species_type, H5T_NATIVE_LLONG, species.data(), species.size(), 0);
    if (velocity_present)
      dataset(f, "/particles/velocity", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, velocity.data(), velocity.size() / 3, 3);
    if (!material.empty()) {
      const hid_t g = H5Gcreate2(f, "material", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      for (const auto& [name, v] : material) {
        const hid_t sp = H5Screate(H5S_SCALAR);
        const hid_t a = H5Acreate2(g, name.c_str(), H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT);
        H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
        H5Aclose(a);
        H5Sclose(sp);
      }
      H5Gclose(g);
    }
    if (extras) {
      const hid_t g = H5Gcreate2(f, "provenance", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      string_attr(g, "tool", "h5py-converter 0.1", false);
      H5Gclose(g);
      string_attr(f, "comment", "written by a test", true);
      const double extra[] = {1, 2, 3};
      dataset(f, "/particles/charge", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, extra, 3, 0);
      const hid_t pg = H5Gopen2(f, "particles", H5P_DEFAULT);
      string_attr(pg, "units", "SI", false);
      H5Gclose(pg);
    }
    H5Fclose(f);
  }

 private:
  static void string_attr(hid_t obj, const char* name, const std::string& v, bool fixed) {
    const hid_t t = H5Tcopy(H5T_C_S1);
    if (fixed) {
      H5Tset_size(t, v.size() + 1);
      H5Tset_strpad(t, H5T_STR_NULLTERM);
    } else {
      H5Tset_size(t, H5T_VARIABLE);
    }
    const hid_t sp = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(obj, name, t, sp, H5P_DEFAULT, H5P_DEFAULT);
    if (fixed) {
      H5Awrite(a, t, v.c_str());
    } else {
      const char* p = v.c_str();
      H5Awrite(a, t, &p);
    }
    H5Aclose(a);
    H5Sclose(sp);
    H5Tclose(t);
  }
  void dataset(hid_t f, const char* name, hid_t ftype, hid_t mtype, const void* data, hsize_t rows, hsize_t cols) const {
    const hsize_t dims[2] = {rows, cols};
    const int rank = cols ? 2 : 1;
    const hid_t sp = H5Screate_simple(rank, dims, nullptr);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    if (chunked_gzip && rows > 0) {
      const hsize_t chunk[2] = {std::max<hsize_t>(1, rows / 2), std::max<hsize_t>(cols, 1)};
      H5Pset_chunk(dcpl, rank, chunk);
      H5Pset_shuffle(dcpl);
      H5Pset_deflate(dcpl, 6);
    }
    const hid_t d = H5Dcreate2(f, name, ftype, sp, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (rows > 0) H5Dwrite(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    H5Dclose(d);
    H5Pclose(dcpl);
    H5Sclose(sp);
  }
};

/// The error message of read_snapshot, or "" if it succeeded.
std::string read_error(const std::string& path) {
  try {
    read_snapshot(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("WRONG EXCEPTION TYPE: ") + e.what();
  }
  return "";
}

struct CliResult {
  int status;
  std::string out, err;
};
/// Runs the granmix executable (if built) with stdout/stderr captured in files.
CliResult run_cli(const TempDir& d, const std::string& args) {
  const std::string o = d.file("cli.out.txt"), e = d.file("cli.err.txt");
  const int rc = std::system((std::string(GRANMIX_EXE) + " " + args + " > '" + o + "' 2> '" + e + "'").c_str());
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  CliResult r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(o), slurp(e)};
  std::filesystem::remove(o);
  std::filesystem::remove(e);
  return r;
}

}  // namespace

TEST(SnapshotIO, RoundTrip) {
  const auto p = tmpfile("granmix_rt.h5");
  Snapshot in = small();
  in.attributes["certificate_residual"] = 1.25e-9;
  in.material.viscosity = 0.5;
  write_snapshot(p, in);
  const Snapshot r = read_snapshot(p);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r.position[1].y, 6e-3);
  EXPECT_EQ(r.radius[1], 5e-4);
  EXPECT_EQ(r.species[1], 1);
  EXPECT_EQ(r.velocity[0].z, 3);
  EXPECT_EQ(r.box.lengths().z, 3e-2);
  EXPECT_EQ(r.step, 42);
  EXPECT_EQ(r.time, 1.5);
  EXPECT_EQ(r.stage, "test");
  EXPECT_DOUBLE_EQ(r.material.stiffness, 5e8);
  EXPECT_DOUBLE_EQ(r.material.viscosity, 0.5);
  EXPECT_EQ(r.material.law, "linear");
  // the state's own attributes come back (a measurement as float64, a count as int64)
  in.attributes["contacts"] = 7;
  write_snapshot(p, in);
  const Snapshot a = read_snapshot(p);
  ASSERT_EQ(a.attributes.size(), 2u);
  EXPECT_EQ(a.attributes.at("certificate_residual"), 1.25e-9);
  EXPECT_EQ(a.attributes.at("contacts"), 7.0);
  // the contact law and its parameters are recorded, and a file read back uses them
  in.material.law = "hertz";
  in.material.hertz_stiffness = 3e12;
  in.material.hertz_restitution = 0.7;
  in.material.hertz_max_overlap = 0.02;
  write_snapshot(p, in);
  const Snapshot h = read_snapshot(p);
  EXPECT_EQ(h.material.law, "hertz");
  EXPECT_EQ(h.material.hertz_stiffness, 3e12);
  EXPECT_EQ(h.material.hertz_restitution, 0.7);
  EXPECT_EQ(h.material.hertz_max_overlap, 0.02);
  std::filesystem::remove(p);
}

TEST(SnapshotIO, RefusesBadDataAndWritesNothing) {
  const auto p = tmpfile("granmix_bad.h5");
  std::filesystem::remove(p);
  Snapshot s = small();
  s.radius[1] = 0.0;
  EXPECT_THROW(write_snapshot(p, s), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(p));
  s = small();
  s.position[0].x = NAN;
  EXPECT_THROW(write_snapshot(p, s), std::invalid_argument);
  s = small();
  s.species.pop_back();
  EXPECT_THROW(write_snapshot(p, s), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(p));
}

TEST(SnapshotIO, MissingFile) { EXPECT_THROW(read_snapshot("/nonexistent/x.h5"), std::runtime_error); }

TEST(SnapshotIO, ValidateNamesTheField) {
  auto msg = [](const Snapshot& s) {
    try {
      s.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  Snapshot s = small();
  EXPECT_EQ(msg(s), "");
  s.radius[0] = -1e-3;
  EXPECT_NE(msg(s).find("/particles/radius"), std::string::npos);
  s = small();
  s.radius[1] = std::numeric_limits<double>::infinity();
  EXPECT_NE(msg(s).find("/particles/radius"), std::string::npos);
  s = small();
  s.velocity[1].z = NAN;
  EXPECT_NE(msg(s).find("/particles/velocity"), std::string::npos);
  s = small();
  s.velocity.pop_back();
  EXPECT_NE(msg(s).find("/particles/velocity"), std::string::npos);
  s = small();
  s.species[0] = 2;
  EXPECT_NE(msg(s).find("/particles/species"), std::string::npos);
  s = small();
  s.radius.push_back(1e-3);
  EXPECT_NE(msg(s).find("/particles/radius"), std::string::npos);
  s = small();
  s.material.density = -1;
  EXPECT_NE(msg(s).find("/material"), std::string::npos);
}

TEST(SnapshotIO, OverwriteWithBadDataKeepsTheOldFile) {
  TempDir d;
  const auto p = d.file("keep.h5");
  write_snapshot(p, small());
  Snapshot bad = small();
  bad.radius[0] = 0;
  EXPECT_THROW(write_snapshot(p, bad), std::invalid_argument);
  EXPECT_EQ(read_snapshot(p).radius[0], 1e-3);
  EXPECT_EQ(d.entries(), 1u) << "no temporary file left behind";
  EXPECT_THROW(write_snapshot(d.file("no/such/dir/x.h5"), small()), std::exception);
  EXPECT_EQ(d.entries(), 1u);
}

// ---------------------------------------------------------------------------------------------
// Malformed files: each must be refused with std::runtime_error naming the field.
struct Malformed {
  const char* name;
  std::function<void(RawFile&)> spoil;
  const char* field;  // substring the message must contain
};

class MalformedSnapshot : public ::testing::TestWithParam<Malformed> {};

TEST_P(MalformedSnapshot, IsRefusedNamingTheField) {
  TempDir d;
  RawFile f;
  GetParam().spoil(f);
  const auto p = d.file("bad.h5");
  f.write(p);
  const std::string err = read_error(p);
  ASSERT_NE(err, "") << "accepted a file with " << GetParam().name;
  EXPECT_EQ(err.find("WRONG EXCEPTION"), std::string::npos) << err;
  EXPECT_NE(err.find(GetParam().field), std::string::npos) << "message does not name " << GetParam().field << ": " << err;
}

const double kNaN = std::nan("");
INSTANTIATE_TEST_SUITE_P(
    SnapshotIO, MalformedSnapshot,
    ::testing::Values(
        Malformed{"no_format", [](RawFile& f) { f.format_present = false; }, "format"},
        Malformed{"wrong_format", [](RawFile& f) { f.format = "lammps-dump"; }, "format"},
        Malformed{"wrong_format_fixed", [](RawFile& f) { f.format = "granmix-snapshot-x"; f.format_fixed_length = true; }, "format"},
        Malformed{"no_version", [](RawFile& f) { f.version_present = false; }, "version"},
        Malformed{"version_3", [](RawFile& f) { f.version = 3; }, "version"},
        Malformed{"version_2_layout_1", [](RawFile& f) { f.version = 2; }, "/h5md"},
        Malformed{"no_box", [](RawFile& f) { f.box_present = false; }, "/box"},
        Malformed{"box_two_lengths", [](RawFile& f) { f.lengths = {1e-2, 1e-2}; }, "/box"},
        Malformed{"box_zero_edge", [](RawFile& f) { f.lengths[1] = 0; }, "/box"},
        Malformed{"box_negative_edge", [](RawFile& f) { f.lengths[2] = -1e-2; }, "/box"},
        Malformed{"box_nan_edge", [](RawFile& f) { f.lengths[0] = kNaN; }, "/box"},
        Malformed{"no_particles_group", [](RawFile& f) { f.particles_group = false; f.position_present = f.radius_present = f.species_present = false; }, "/particles"},
        Malformed{"no_position", [](RawFile& f) { f.position_present = false; }, "/particles/position"},
        Malformed{"no_radius", [](RawFile& f) { f.radius_present = false; }, "/particles/radius"},
        Malformed{"no_species", [](RawFile& f) { f.species_present = false; }, "/particles/species"},
        Malformed{"position_two_columns", [](RawFile& f) { f.position = {1e-3, 1e-3, 2e-3, 2e-3, 3e-3, 3e-3}; f.position_cols = 2; }, "/particles/position"},
        Malformed{"position_rank1", [](RawFile& f) { f.position_cols = 0; }, "/particles/position"},
        Malformed{"radius_too_short", [](RawFile& f) { f.radius.pop_back(); }, "/particles/radius"},
        Malformed{"radius_too_long", [](RawFile& f) { f.radius.push_back(1e-3); }, "/particles/radius"},
        Malformed{"species_too_short", [](RawFile& f) { f.species.pop_back(); }, "/particles/species"},
        Malformed{"velocity_rows", [](RawFile& f) { f.velocity_present = true; f.velocity = {0, 0, 0, 1, 1, 1}; }, "/particles/velocity"},
        Malformed{"position_nan", [](RawFile& f) { f.position[4] = kNaN; }, "/particles/position"},
        Malformed{"position_inf", [](RawFile& f) { f.position[0] = std::numeric_limits<double>::infinity(); }, "/particles/position"},
        Malformed{"radius_nan", [](RawFile& f) { f.radius[1] = kNaN; }, "/particles/radius"},
        Malformed{"radius_zero", [](RawFile& f) { f.radius[0] = 0; }, "/particles/radius"},
        Malformed{"radius_negative", [](RawFile& f) { f.radius[2] = -5e-4; }, "/particles/radius"},
        Malformed{"velocity_nan", [](RawFile& f) { f.velocity_present = true; f.velocity = {0, 0, 0, kNaN, 0, 0, 1, 1, 1}; }, "/particles/velocity"},
        Malformed{"species_2", [](RawFile& f) { f.species[2] = 2; }, "/particles/species"},
        Malformed{"species_negative", [](RawFile& f) { f.species[0] = -1; }, "/particles/species"},
        Malformed{"material_density_zero", [](RawFile& f) { f.material = {{"density", 0.0}}; }, "density"},
        Malformed{"material_stiffness_nan", [](RawFile& f) { f.material = {{"stiffness", kNaN}}; }, "stiffness"},
        Malformed{"material_viscosity_negative", [](RawFile& f) { f.material = {{"viscosity", -1.0}}; }, "viscosity"}),
    [](const ::testing::TestParamInfo<Malformed>& info) { return std::string(info.param.name); });

TEST(SnapshotIO, NotAnHdf5File) {
  TempDir d;
  const auto p = d.file("text.h5");
  std::ofstream(p) << "granmix-snapshot\n";
  EXPECT_NE(read_error(p).find("HDF5"), std::string::npos);
}

/// The CLI refuses a malformed snapshot with one line on stderr naming the field, exits non-zero
/// and writes no output file.
TEST(SnapshotIO, CliRefusesMalformedSnapshotAndWritesNothing) {
  ASSERT_TRUE(std::filesystem::exists(GRANMIX_EXE)) << "granmix not built at " << GRANMIX_EXE;
  TempDir d;
  RawFile f;
  f.radius[1] = -1e-3;
  const auto bad = d.file("bad.h5");
  f.write(bad);
  const auto before = d.entries();
  for (const std::string args : {"contacts '" + bad + "' --detector hgrid --out '" + d.file("c.csv") + "'",
                                 "step '" + bad + "' --steps 3 --out '" + d.file("s.h5") + "'"}) {
    SCOPED_TRACE(args);
    const CliResult r = run_cli(d, args);
    EXPECT_NE(r.status, 0);
    EXPECT_NE(r.err.find("/particles/radius"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one-line reason: " << r.err;
    EXPECT_EQ(d.entries(), before) << "something was written";
  }
  // and the well-formed version of the same file works
  RawFile good;
  good.write(bad);
  const CliResult r = run_cli(d, "contacts '" + bad + "' --detector cells --out '" + d.file("c.csv") + "'");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(d.file("c.csv")));
}

// ---------------------------------------------------------------------------------------------
// Files written by other tools with other storage choices are accepted.
TEST(SnapshotIO, AcceptsOtherStorage) {
  TempDir d;
  struct Variant {
    const char* name;
    std::function<void(RawFile&)> change;
  };
  const std::vector<Variant> variants = {
      {"plain", [](RawFile&) {}},
      {"chunked_gzip", [](RawFile& f) { f.chunked_gzip = true; f.velocity_present = true; f.velocity = {1, 2, 3, 4, 5, 6, 7, 8, 9}; }},
      {"float32_positions", [](RawFile& f) { f.position_type = H5T_IEEE_F32LE; }},
      {"float32_radius_bigendian", [](RawFile& f) { f.radius_type = H5T_IEEE_F32BE; }},
      {"int64_species", [](RawFile& f) { f.species_type = H5T_STD_I64LE; }},
      {"uint8_species", [](RawFile& f) { f.species_type = H5T_STD_U8LE; }},
      {"fixed_length_format", [](RawFile& f) { f.format_fixed_length = true; }},
      {"version_int32", [](RawFile& f) { f.version_type = H5T_STD_I32LE; }},
      {"version_double", [](RawFile& f) { f.version_type = H5T_IEEE_F64LE; }},
      {"extra_groups_and_attributes", [](RawFile& f) { f.extras = true; }},
      {"partial_material", [](RawFile& f) { f.material = {{"viscosity", 0.25}}; }},
      {"all_of_them", [](RawFile& f) {
         f.chunked_gzip = true;
         f.position_type = H5T_IEEE_F32LE;
         f.species_type = H5T_STD_I64LE;
         f.format_fixed_length = true;
         f.extras = true;
       }},
  };
  for (const auto& v : variants) {
    SCOPED_TRACE(v.name);
    RawFile f;
    v.change(f);
    const auto p = d.file(std::string(v.name) + ".h5");
    f.write(p);
    Snapshot s;
    ASSERT_NO_THROW(s = read_snapshot(p)) << read_error(p);
    ASSERT_EQ(s.size(), 3u);
    const double tol = f.position_type == H5T_IEEE_F32LE ? 1e-9 : 0.0;
    EXPECT_NEAR(s.position[2].x, 8e-3, tol);
    EXPECT_NEAR(s.position[2].z, 9e-3, tol);
    EXPECT_NEAR(s.radius[2], 5e-4, f.radius_type == H5T_IEEE_F32BE ? 1e-10 : 0.0);
    EXPECT_EQ(s.species[0], 0);
    EXPECT_EQ(s.species[2], 1);
    EXPECT_EQ(s.box.lengths().y, 1e-2);
    EXPECT_EQ(s.velocity.empty(), !f.velocity_present);
    if (f.velocity_present) EXPECT_EQ(s.velocity[2].y, 8);
    if (!f.material.empty()) {
      EXPECT_EQ(s.material.viscosity, 0.25);
      EXPECT_EQ(s.material.stiffness, 5e8) << "absent attributes keep the paper's values";
    } else {
      EXPECT_EQ(s.material.density, 2000);
      EXPECT_EQ(s.material.stiffness, 5e8);
      EXPECT_EQ(s.material.viscosity, 1.0);
      EXPECT_EQ(s.material.background_viscosity, 0.1);
    }
  }
}

TEST(SnapshotIO, WrapsPositionsOutsideTheBox) {
  TempDir d;
  RawFile f;
  f.position = {-1e-3, 1.2e-2, 1e-3, 5e-3, -2.5e-2, 5e-3, 1e-2, 2e-3, 9e-3};
  const auto p = d.file("outside.h5");
  f.write(p);
  const Snapshot s = read_snapshot(p);
  EXPECT_NEAR(s.position[0].x, 9e-3, 1e-15);
  EXPECT_NEAR(s.position[0].y, 2e-3, 1e-15);
  EXPECT_NEAR(s.position[1].y, 5e-3, 1e-15);
  EXPECT_EQ(s.position[2].x, 0.0) << "x = L wraps to 0";
  for (const auto& x : s.position)
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(x[k], 0);
      EXPECT_LT(x[k], 1e-2);
    }
}

TEST(SnapshotIO, EmptyPacking) {
  TempDir d;
  RawFile f;
  f.position.clear();
  f.radius.clear();
  f.species.clear();
  const auto p = d.file("empty.h5");
  f.write(p);
  Snapshot s;
  ASSERT_NO_THROW(s = read_snapshot(p)) << read_error(p);
  EXPECT_EQ(s.size(), 0u);
}

TEST(SnapshotIO, WrittenFileFollowsTheContract) {
  // what another tool (h5py) would check: attributes, dataset types and shapes
  TempDir d;
  const auto p = d.file("c.h5");
  write_snapshot(p, small());
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  auto dims_of = [&](const char* name, H5T_class_t cls, std::size_t size) {
    const hid_t ds = H5Dopen2(f, name, H5P_DEFAULT);
    EXPECT_GE(ds, 0) << name;
    const hid_t t = H5Dget_type(ds);
    EXPECT_EQ(H5Tget_class(t), cls) << name;
    EXPECT_EQ(H5Tget_size(t), size) << name;
    const hid_t sp = H5Dget_space(ds);
    hsize_t dims[H5S_MAX_RANK] = {};  // any rank: position/value is (1, N, 3)
    const int r = H5Sget_simple_extent_dims(sp, dims, nullptr);
    H5Sclose(sp);
    H5Tclose(t);
    H5Dclose(ds);
    return std::vector<hsize_t>(dims, dims + r);
  };
  const std::string P = "/particles/trajectory";
  EXPECT_EQ(dims_of((P + "/position/value").c_str(), H5T_FLOAT, 8), (std::vector<hsize_t>{1, 2, 3}));
  EXPECT_EQ(dims_of((P + "/position/step").c_str(), H5T_INTEGER, 8), (std::vector<hsize_t>{1}));
  EXPECT_EQ(dims_of((P + "/position/time").c_str(), H5T_FLOAT, 8), (std::vector<hsize_t>{1}));
  EXPECT_EQ(dims_of((P + "/box/edges/value").c_str(), H5T_FLOAT, 8), (std::vector<hsize_t>{1, 3, 3}));
  EXPECT_EQ(dims_of((P + "/radius").c_str(), H5T_FLOAT, 8), (std::vector<hsize_t>{2}));
  EXPECT_EQ(dims_of((P + "/species").c_str(), H5T_INTEGER, 4), (std::vector<hsize_t>{2}));
  EXPECT_EQ(dims_of((P + "/id").c_str(), H5T_INTEGER, 8), (std::vector<hsize_t>{2}));
  EXPECT_EQ(dims_of((P + "/velocity/value").c_str(), H5T_FLOAT, 8), (std::vector<hsize_t>{1, 2, 3}));
  EXPECT_GT(H5Aexists(f, "format"), 0);
  EXPECT_GT(H5Aexists(f, "version"), 0);
  for (const char* g : {"/h5md", "/h5md/author", "/h5md/creator", "/h5md/modules/units", "/h5md/modules/granmix"})
    EXPECT_GT(H5Lexists(f, g, H5P_DEFAULT), 0) << g;
  const hid_t box = H5Gopen2(f, (P + "/box").c_str(), H5P_DEFAULT);
  EXPECT_GT(H5Aexists(box, "dimension"), 0);
  EXPECT_GT(H5Aexists(box, "boundary"), 0);
  H5Gclose(box);
  // step and time are one pair of datasets, hard-linked into each time-dependent element
  H5O_info_t a{}, b{}, c{};
  H5Oget_info_by_name(f, (P + "/position/step").c_str(), &a, H5P_DEFAULT);
  H5Oget_info_by_name(f, (P + "/box/edges/step").c_str(), &b, H5P_DEFAULT);
  H5Oget_info_by_name(f, (P + "/velocity/step").c_str(), &c, H5P_DEFAULT);
  EXPECT_EQ(a.addr, b.addr);
  EXPECT_EQ(a.addr, c.addr);
  const hid_t mat = H5Gopen2(f, "/granmix/material", H5P_DEFAULT);
  for (const char* x : {"density", "stiffness", "viscosity", "background_viscosity", "law"}) EXPECT_GT(H5Aexists(mat, x), 0) << x;
  H5Gclose(mat);
  const hid_t st = H5Gopen2(f, "/granmix/state", H5P_DEFAULT);
  EXPECT_GT(H5Aexists(st, "stage"), 0);
  H5Gclose(st);
  H5Fclose(f);
}

TEST(SnapshotIO, ReadsFormatVersion1) {
  // a file of the version-1 layout as granmix wrote it (import-lammps of fuzz/make_corpus.py's
  // velocities.data), committed: old snapshots keep reading
  const Snapshot s = read_snapshot(std::string(GRANMIX_SOURCE_DIR) + "/tests/io/data/snapshot_v1.h5");
  ASSERT_EQ(s.size(), 4u);
  EXPECT_DOUBLE_EQ(s.box.lengths().x, 0.01);
  EXPECT_DOUBLE_EQ(s.position[0].y, 0.006);
  EXPECT_DOUBLE_EQ(s.position[2].x, 0.009);
  EXPECT_DOUBLE_EQ(s.radius[3], 0.0005);
  EXPECT_EQ(s.species, (std::vector<std::int32_t>{0, 0, 1, 1}));
  ASSERT_EQ(s.velocity.size(), 4u);
  EXPECT_DOUBLE_EQ(s.velocity[2].z, -0.3);
  EXPECT_DOUBLE_EQ(s.material.viscosity, 1.0);
  EXPECT_DOUBLE_EQ(s.material.background_viscosity, 0.1);
  EXPECT_EQ(s.stage, "import-lammps");
  // and written again, it is version 2 with the same content
  TempDir d;
  write_snapshot(d.file("v2.h5"), s);
  const Snapshot back = read_snapshot(d.file("v2.h5"));
  EXPECT_EQ(back.position[2].x, s.position[2].x);
  EXPECT_EQ(back.velocity[2].z, s.velocity[2].z);
  EXPECT_EQ(back.stage, s.stage);
  EXPECT_EQ(back.material.background_viscosity, 0.1);
}

namespace {
// A version-2 file written by write_snapshot, then one object replaced (HDF5 C API) by a
// dataset of `dims` holding `values` (or removed when `dims` is empty).
std::string edited_v2(const TempDir& d, const char* name, const std::vector<hsize_t>& dims,
                      const std::vector<double>& values) {
  const std::string p = d.file(std::string("v2_") + std::to_string(std::hash<std::string>{}(name)) + ".h5");
  write_snapshot(p, small());
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  EXPECT_GE(f, 0);
  EXPECT_GE(H5Ldelete(f, name, H5P_DEFAULT), 0) << name;
  if (!dims.empty()) {
    const hid_t sp = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    const hid_t ds = H5Dcreate2(f, name, H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    EXPECT_GE(ds, 0) << name;
    H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    H5Dclose(ds);
    H5Sclose(sp);
  }
  H5Fclose(f);
  return p;
}

std::string refusal(const std::string& p) {
  try {
    read_snapshot(p);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(read without error)";
}
}  // namespace

TEST(SnapshotIO, MalformedVersion2IsRefusedNamingTheField) {
  TempDir d;
  const std::string P = "/particles/trajectory";
  struct Case {
    std::string name;
    std::vector<hsize_t> dims;
    std::vector<double> values;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {P + "/position/value", {}, {}, "position/value"},
      {P + "/position/value", {2, 2, 3}, std::vector<double>(12, 1e-3), "expected (1,N,3)"},  // two frames
      {P + "/position/value", {1, 3, 3}, std::vector<double>(9, 1e-3), "/particles/trajectory/radius has 2 entries"},
      {P + "/box/edges/value", {1, 3, 3}, {1e-2, 1e-3, 0, 0, 2e-2, 0, 0, 0, 3e-2}, "diagonal"},
      {P + "/box/edges/value", {1, 3}, {1e-2, 2e-2, 3e-2}, "box/edges/value"},
      {P + "/box/edges/value", {1, 3, 3}, {1e-2, 0, 0, 0, -2e-2, 0, 0, 0, 3e-2}, "edges > 0"},
      {P + "/id", {2}, {1, 0}, "id must be 0 ... N-1"},
      {P + "/radius", {}, {}, "radius"},
      {P + "/species", {2}, {0, 2}, "species"},
      {P + "/velocity/value", {1, 1, 3}, {0, 0, 0}, "velocity/value has 1 rows"},
      {"/h5md", {}, {}, "/h5md"},
  };
  for (const auto& c : cases) {
    const std::string msg = refusal(edited_v2(d, c.name.c_str(), c.dims, c.values));
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.name << ": " << msg;
  }
  // the unedited file reads, with its time and step from position/time and position/step
  const std::string ok = d.file("ok.h5");
  write_snapshot(ok, small());
  const Snapshot s = read_snapshot(ok);
  EXPECT_EQ(s.time, 1.5);
  EXPECT_EQ(s.step, 42);
  EXPECT_EQ(s.stage, "test");
}

TEST(SnapshotIO, IntegralStateAttributesAreStoredAsIntegers) {
  TempDir d;
  Snapshot s = small();
  s.attributes = {{"contacts", 12.0}, {"seed", 7.0}, {"p", 0.5}, {"eq_passes", 1.0}};
  const std::string p = d.file("ints.h5");
  write_snapshot(p, s);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t g = H5Gopen2(f, "/granmix/state", H5P_DEFAULT);
  for (const auto& [name, cls] : std::vector<std::pair<const char*, H5T_class_t>>{
           {"contacts", H5T_INTEGER}, {"seed", H5T_INTEGER}, {"eq_passes", H5T_INTEGER}, {"p", H5T_FLOAT}}) {
    const hid_t a = H5Aopen(g, name, H5P_DEFAULT);
    const hid_t t = H5Aget_type(a);
    EXPECT_EQ(H5Tget_class(t), cls) << name;
    double v = -1;
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    EXPECT_EQ(v, s.attributes.at(name)) << name;
    H5Tclose(t);
    H5Aclose(a);
  }
  H5Gclose(g);
  H5Fclose(f);
}
