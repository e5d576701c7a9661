// LAMMPS data files (atom_style sphere): files written by LAMMPS' own write_data (tests/data/:
// the peer's packed state W1, and a small bidisperse packing at the W2 size ratio), the header
// forms the reader accepts, round trips, refusal of files granmix cannot represent, and the
// material: recorded in the title line, given as import-lammps options, refused when missing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

#include "support/temp_dir.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/lammps_data.hpp"
#include "granmix/snapshot.hpp"
#include "support/data.hpp"

using namespace granmix;

namespace {

using TempDir = granmix::testing::TestDir;

/// gunzips a shipped LAMMPS data file (tests/data/NAME.gz) into `dir`.
std::string shipped(const TempDir& d, const std::string& name) {
  const std::string out = d.file(name);
  granmix::testing::gunzip_data(name, out);
  return out;
}

int run(const std::string& args) { return std::system((std::string(GRANMIX_EXE) + " " + args + " > /dev/null").c_str()); }

std::string error_of(const std::string& path) {
  try {
    read_lammps_data(path);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

/// The paper's material as import-lammps options: LAMMPS' own files record none.
const std::string kPaperMaterial = " --law linear --stiffness 5e8 --viscosity 1 --background-viscosity 0.1";

const double kEdge = 2.625705e-2;  // README: box edge of both packed states at nu = 0.82

}  // namespace

TEST(LammpsData, PackedW1) {
  TempDir d;
  const std::string p = shipped(d, "packed_w1.data");
  const Snapshot s = read_lammps_data(p);
  ASSERT_EQ(s.size(), 1050u);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(s.box.lengths()[k], kEdge, 1e-8);
  double vs = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(s.radius[i], 1.5e-3);
    EXPECT_EQ(s.species[i], 0);
    vs += 4.0 / 3.0 * M_PI * std::pow(s.radius[i], 3);
  }
  EXPECT_NEAR(vs / s.box.volume(), 0.82, 1e-4);
  EXPECT_EQ(s.material.density, 2000);
  EXPECT_EQ(s.velocity.size(), 1050u) << "W1 has a Velocities section";
  // the first atom of the file (id 1): 0.022328754353848894 0.012424277748421841 0.02563568733383065
  EXPECT_DOUBLE_EQ(s.position[0].x, 0.022328754353848894);
  EXPECT_DOUBLE_EQ(s.position[0].z, 0.02563568733383065);
}

TEST(LammpsData, PackedBidisperseFromLammpsWriteData) {
  // 40 A + 900 B (r_B/r_A = (0.05 * 40 / 900)^(1/3) = 0.1305, the size ratio of the paper's W2)
  // compressed to nu = 0.82 by Debian's LAMMPS (tests/data/README.md): type 2 -> species B,
  // diameters -> radii, image flags ignored, Velocities read.
  TempDir d;
  const std::string p = shipped(d, "packed_small_bidisperse.data");
  const Snapshot s = read_lammps_data(p);
  ASSERT_EQ(s.size(), 940u);
  const double edge = 0.00897978505936314;  // "0 0.00897978505936314 xlo xhi" in the file
  for (int k = 0; k < 3; ++k) EXPECT_EQ(s.box.lengths()[k], edge);
  std::size_t na = 0, nb = 0;
  std::set<double> rb;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s.species[i] == 0) {
      ++na;
      EXPECT_EQ(s.radius[i], 1.5e-3);
    } else {
      ++nb;
      rb.insert(s.radius[i]);
    }
  }
  EXPECT_EQ(na, 40u);
  EXPECT_EQ(nb, 900u);
  ASSERT_EQ(rb.size(), 1u);
  EXPECT_EQ(*rb.begin(), 0.5 * 0.00039148676412);  // the file's diameter
  EXPECT_NEAR(*rb.begin() / 1.5e-3, 0.1305, 1e-4);
  double vs = 0;
  for (double r : s.radius) vs += 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_NEAR(vs / s.box.volume(), 0.82, 1e-6);
  for (const auto& x : s.position)
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(x[k], 0);
      EXPECT_LT(x[k], edge);
    }
  EXPECT_EQ(s.material.density, 2000);
  ASSERT_EQ(s.velocity.size(), 940u);
  // atom 1 (ordered by id): "1 1 0.003 2000 0.003138942921837406 0.0049427081895763465 ..."
  EXPECT_EQ(s.species[0], 0);
  EXPECT_DOUBLE_EQ(s.position[0].x, 0.003138942921837406);
  EXPECT_DOUBLE_EQ(s.position[0].y, 0.0049427081895763465);
  // atom 41 is the first B: "41 2 0.00039148676412 2000 0.005655018798446915 ..."
  EXPECT_EQ(s.species[40], 1);
  EXPECT_DOUBLE_EQ(s.position[40].x, 0.005655018798446915);
}

TEST(LammpsData, HeaderFormsTheReaderAccepts) {
  // tests/data/lammps_header_forms.data: comments, indented counts, an offset box in mixed
  // number formats, a Masses section, Atoms without the style comment, with and without image
  // flags, ids out of order, a Velocities section with a comment.
  const Snapshot s = read_lammps_data(granmix::testing::data_file("lammps_header_forms.data"));
  ASSERT_EQ(s.size(), 4u);
  EXPECT_NEAR(s.box.lengths().x, 0.02, 1e-15);
  EXPECT_NEAR(s.box.lengths().y, 0.02, 1e-15);
  EXPECT_NEAR(s.box.lengths().z, 0.02, 1e-15);
  const int species[4] = {0, 0, 1, 1};
  const double radius[4] = {1.5e-3, 1.5e-3, 5e-4, 5e-4};
  // relative to (xlo, ylo, zlo) = (-0.005, 0.01, 0), wrapped into the box
  const Vec3 pos[4] = {{0.010, 0.010, 0.010}, {0.001, 0.001, 0.001}, {0.001, 0.002, 0.005}, {0.0175, 0.015, 0.019}};
  const Vec3 vel[4] = {{1, 2, 3}, {0.5, -0.5, 1e-3}, {-1.5, 0.25, 0}, {0, 0, -7}};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(s.species[i], species[i]) << i;
    EXPECT_EQ(s.radius[i], radius[i]) << i;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(s.position[i][k], pos[i][k], 1e-15) << "atom id " << i + 1 << " axis " << k;
      EXPECT_EQ(s.velocity[i][k], vel[i][k]) << "atom id " << i + 1 << " axis " << k;
    }
  }
  EXPECT_EQ(s.material.density, 2000);
}

TEST(LammpsData, CliExportThenImportReproducesALammpsFile) {
  // LAMMPS' file -> import-lammps -> export-lammps -> read: the same state to the last bit
  TempDir d;
  const std::string p = shipped(d, "packed_small_bidisperse.data");
  const std::string h5 = d.file("s.h5"), back = d.file("back.data");
  ASSERT_EQ(run("import-lammps '" + p + "' --out '" + h5 + "'" + kPaperMaterial), 0);
  ASSERT_EQ(run("export-lammps '" + h5 + "' --out '" + back + "'"), 0);
  const Snapshot a = read_lammps_data(p), b = read_lammps_data(back);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.species[i], b.species[i]);
    ASSERT_EQ(a.radius[i], b.radius[i]);
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(a.position[i][k], b.position[i][k]);
      ASSERT_EQ(a.velocity[i][k], b.velocity[i][k]);
    }
  }
  EXPECT_EQ(a.box.lengths().x, b.box.lengths().x);
}

TEST(LammpsData, RoundTripAndOffsetBox) {
  TempDir d;
  const std::string p = d.file("in.data");
  std::ofstream(p) << "title line mentioning atoms\n\n3 atoms\n2 atom types\n\n"
                      "-0.01 0.01 xlo xhi\n0 0.02 ylo yhi\n0.5 0.53 zlo zhi\n\n"
                      "Atoms # sphere\n\n"
                      "3 2 0.0004 2000 0.005 0.001 0.52 0 0 0\n"
                      "1 1 0.003 2000 -0.009 0.019 0.501 1 0 0\n"
                      "2 1 0.003 2000 0.0 0.01 0.515\n\n"
                      "Velocities\n\n1 0.1 0.2 0.3 0 0 0\n3 -1 -2 -3 0 0 0\n2 5 6 7 0 0 0\n";
  const Snapshot s = read_lammps_data(p);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_NEAR(s.box.lengths().x, 0.02, 1e-15);
  EXPECT_NEAR(s.box.lengths().z, 0.03, 1e-15);
  // ordered by atom id; positions relative to (xlo, ylo, zlo)
  EXPECT_EQ(s.species[0], 0);
  EXPECT_EQ(s.species[2], 1);
  EXPECT_EQ(s.radius[2], 0.0002);
  EXPECT_NEAR(s.position[0].x, 0.001, 1e-15);
  EXPECT_NEAR(s.position[0].z, 0.001, 1e-12);
  EXPECT_NEAR(s.position[2].x, 0.015, 1e-15);
  EXPECT_EQ(s.velocity[0].y, 0.2);
  EXPECT_EQ(s.velocity[2].x, -1);

  const std::string q = d.file("out.data");
  write_lammps_data(q, s);
  const Snapshot t = read_lammps_data(q);
  ASSERT_EQ(t.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(t.radius[i], s.radius[i]);
    EXPECT_EQ(t.species[i], s.species[i]);
    EXPECT_EQ(t.position[i].x, s.position[i].x) << "17 significant digits survive";
    EXPECT_EQ(t.velocity[i].z, s.velocity[i].z);
  }
}

TEST(LammpsData, RefusesWhatGranmixCannotRepresent) {
  TempDir d;
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(d.file(name)) << text;
    return d.file(name);
  };
  const std::string head = "t\n\n2 atoms\n1 atom types\n\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\n";
  const std::string atoms = "Atoms # sphere\n\n1 1 0.1 2000 0.1 0.1 0.1\n2 1 0.1 2000 0.5 0.5 0.5\n";
  EXPECT_EQ(error_of(write("ok.data", head + atoms)), "");
  EXPECT_NE(error_of(write("count.data", "t\n\n3 atoms\n1 atom types\n\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\n" + atoms))
                .find("atoms"),
            std::string::npos);
  EXPECT_NE(error_of(write("nobox.data", "t\n\n2 atoms\n\n0 1 xlo xhi\n0 1 ylo yhi\n\n" + atoms)).find("zlo"),
            std::string::npos);
  EXPECT_NE(error_of(write("tri.data", head + "0 0 0 xy xz yz\n\n" + atoms)).find("triclinic"), std::string::npos);
  EXPECT_NE(error_of(write("style.data", head + "Atoms # atomic\n\n1 1 0.1 0.1 0.1\n2 1 0.5 0.5 0.5\n")), "");
  EXPECT_NE(error_of(write("rho.data", head + "Atoms # sphere\n\n1 1 0.1 2000 0.1 0.1 0.1\n2 1 0.1 2500 0.5 0.5 0.5\n"))
                .find("densit"),
            std::string::npos);
  EXPECT_NE(error_of(write("zero_d.data", head + "Atoms # sphere\n\n1 1 0.0 2000 0.1 0.1 0.1\n2 1 0.1 2000 0.5 0.5 0.5\n"))
                .find("radius"),
            std::string::npos);
  EXPECT_NE(error_of(write("bonds.data", head + atoms + "\nBonds\n\n1 1 1 2\n")).find("Bonds"), std::string::npos);
  EXPECT_NE(error_of(d.file("missing.data")), "");
}

TEST(LammpsData, CliImportMatchesTheReader) {
  TempDir d;
  const std::string p = shipped(d, "packed_w1.data");
  const std::string out = d.file("w1.h5");
  ASSERT_EQ(run("import-lammps '" + p + "' --out '" + out + "'" + kPaperMaterial), 0);
  const Snapshot a = read_lammps_data(p), b = read_snapshot(out);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); i += 37) {
    EXPECT_EQ(a.position[i].y, b.position[i].y);
    EXPECT_EQ(a.radius[i], b.radius[i]);
  }
  EXPECT_EQ(b.box.lengths().x, a.box.lengths().x);
}

TEST(LammpsData, VelocitiesMustMatchTheAtomIds) {
  // A Velocities section that lists an id the Atoms section does not have (same count) is a
  // broken file; accepting it would give atom 3 the velocity of "atom 4".
  TempDir d;
  const std::string p = d.file("vel.data");
  std::ofstream(p) << "t\n\n3 atoms\n1 atom types\n\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\n"
                      "Atoms # sphere\n\n1 1 0.1 2000 0.1 0.1 0.1\n2 1 0.1 2000 0.5 0.5 0.5\n3 1 0.1 2000 0.8 0.2 0.5\n\n"
                      "Velocities\n\n1 1 0 0 0 0 0\n2 2 0 0 0 0 0\n4 4 0 0 0 0 0\n";
  EXPECT_NE(error_of(p), "") << "Velocities id 4 has no atom";
}

TEST(LammpsData, WriterRecordsTheMaterialAndTheReaderRestoresIt) {
  TempDir d;
  Snapshot s = read_lammps_data(shipped(d, "packed_small_bidisperse.data"));
  s.material.stiffness = 7.25e8;
  s.material.viscosity = 0.3;
  s.material.background_viscosity = 0.05;
  const std::string q = d.file("rec.data");
  write_lammps_data(q, s);
  std::ifstream in(q);
  std::string title;
  std::getline(in, title);
  EXPECT_NE(title.find("granmix material: law=linear stiffness=7.25e+08 viscosity=0.3 background_viscosity=0.05"),
            std::string::npos)
      << title;
  const LammpsData back = read_lammps_data_file(q);
  ASSERT_TRUE(back.recorded.law.has_value());
  EXPECT_EQ(back.recorded.values.size(), 3u) << "the linear law's parameters only";
  EXPECT_EQ(back.snapshot.material, s.material) << "every parameter to the last bit";
  // the Hertz law records its own parameters
  s.material.law = "hertz";
  s.material.hertz_stiffness = 2.5e12;
  s.material.hertz_restitution = 0.7;
  s.material.hertz_max_overlap = 0.1;
  write_lammps_data(q, s);
  const LammpsData h = read_lammps_data_file(q);
  EXPECT_EQ(h.snapshot.material.law, "hertz");
  EXPECT_EQ(h.snapshot.material.hertz_stiffness, 2.5e12);
  EXPECT_EQ(h.snapshot.material.hertz_restitution, 0.7);
  EXPECT_EQ(h.snapshot.material.hertz_max_overlap, 0.1);
  EXPECT_EQ(h.recorded.values.count("stiffness"), 0u);
}

TEST(LammpsData, MaterialFromOptionsOverTheRecordAndMissingOnesRefused) {
  MaterialRecord rec = parse_material_record("x; granmix material: law=linear stiffness=6e8 viscosity=0.5", "t");
  MaterialRecord given;
  // background_viscosity is in neither: refused, naming it and its option
  try {
    (void)resolve_material(given, rec, 2000, "f.data");
    ADD_FAILURE() << "a missing background_viscosity was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("background_viscosity (--background-viscosity)"), std::string::npos) << m;
    EXPECT_EQ(m.find("stiffness"), std::string::npos) << "stiffness is recorded: " << m;
    EXPECT_NE(m.find("f.data"), std::string::npos) << m;
  }
  given.values["background_viscosity"] = 0.2;
  given.values["stiffness"] = 9e8;  // the option wins over the record
  const Material m = resolve_material(given, rec, 2500, "f.data");
  EXPECT_EQ(m.stiffness, 9e8);
  EXPECT_EQ(m.viscosity, 0.5);
  EXPECT_EQ(m.background_viscosity, 0.2);
  EXPECT_EQ(m.density, 2500);
  // no law anywhere: refused, naming --law
  try {
    (void)resolve_material(MaterialRecord{}, MaterialRecord{}, 2000, "g.data");
    ADD_FAILURE() << "a missing law was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--law"), std::string::npos) << e.what();
  }
  // a value Material::validate refuses
  given.values["viscosity"] = -1;
  EXPECT_THROW((void)resolve_material(given, rec, 2000, "f.data"), std::invalid_argument);
  // malformed records
  EXPECT_THROW((void)parse_material_record("granmix material: stiffness=abc", "t"), std::invalid_argument);
  EXPECT_THROW((void)parse_material_record("granmix material: colour=red", "t"), std::invalid_argument);
  EXPECT_THROW((void)parse_material_record("granmix material: stiffness", "t"), std::invalid_argument);
  EXPECT_TRUE(parse_material_record("LAMMPS data file via write_data, version 29 Sep 2021", "t").empty());
}

TEST(LammpsData, CliImportTakesTheMaterialFromTheRecordOrTheOptionsAndRefusesNone) {
  TempDir d;
  const std::string p = shipped(d, "packed_w1.data");  // LAMMPS' write_data: no record
  const std::string out = d.file("w1.h5");
  const std::string err = d.file("err.txt");
  const int rc = std::system((std::string(GRANMIX_EXE) + " import-lammps '" + p + "' --out '" + out + "' > /dev/null 2> '" +
                              err + "'").c_str());
  EXPECT_NE(rc, 0) << "a file without a material record and no options was imported";
  std::ifstream e(err);
  const std::string msg((std::istreambuf_iterator<char>(e)), std::istreambuf_iterator<char>());
  EXPECT_NE(msg.find("--law"), std::string::npos) << msg;
  EXPECT_FALSE(std::filesystem::exists(out)) << "no output on a refusal";
  // options alone
  ASSERT_EQ(run("import-lammps '" + p + "' --out '" + out + "' --law linear --stiffness 6e8 --viscosity 0.75 "
                "--background-viscosity 0.2"),
            0);
  Snapshot s = read_snapshot(out);
  EXPECT_EQ(s.material.stiffness, 6e8);
  EXPECT_EQ(s.material.viscosity, 0.75);
  EXPECT_EQ(s.material.background_viscosity, 0.2);
  // a granmix-written file: its record alone, and an option over it
  s.material.stiffness = 8e8;
  const std::string q = d.file("rec.data");
  write_lammps_data(q, s);
  const std::string out2 = d.file("rec.h5");
  ASSERT_EQ(run("import-lammps '" + q + "' --out '" + out2 + "'"), 0);
  EXPECT_EQ(read_snapshot(out2).material, s.material);
  std::filesystem::remove(out2);
  ASSERT_EQ(run("import-lammps '" + q + "' --out '" + out2 + "' --viscosity 0.5"), 0);
  EXPECT_EQ(read_snapshot(out2).material.viscosity, 0.5);
  EXPECT_EQ(read_snapshot(out2).material.stiffness, 8e8);
}
