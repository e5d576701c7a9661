// The error paths of every command, through the real binary: a missing input, an input that is
// not what the command reads (a text file given as the HDF5 snapshot), an unknown option and a
// bad option value each give a non-zero exit, one message on stderr naming the file / option /
// value, and leave no output file behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "apps/cli.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/box.hpp"
#include "support/packing.hpp"

namespace fs = std::filesystem;
using namespace granmix;
using granmix::testing::CliDir;
using granmix::testing::CliResult;

namespace {

/// A valid snapshot every command can work on: a simple cubic lattice of spheres overlapping
/// by 1% of the diameter (6 balanced contacts each: static, certifiable, with a bulk modulus).
std::string good_snapshot(const CliDir& d) {
  const Snapshot s = granmix::testing::simple_cubic_lattice();
  const std::string p = d.file("good.h5");
  write_snapshot(p, s);
  return p;
}

/// One command's error cases. `out_opt` names the option that writes a file ("" if none);
/// `bad` is a bad option value with the text the message must contain.
struct Cmd {
  std::string name, out_opt, extra, bad_args, bad_text;
};

const std::vector<Cmd>& snapshot_commands() {
  static const std::vector<Cmd> c{
      {"contacts", "--out", "", "--detector nope", "nope"},
      {"analyze", "--out", "", "--min-contacts -3", "-3"},
      {"step", "--out", "--steps 10", "--steps 10 --dt-fraction 0.5", "0.5"},
      {"pores", "--out", "", "--bins 0", "0"},
      {"certify", "--polish", "", "--linear-solver nope", "nope"},
      {"modulus", "", "", "--method nope", "nope"},
      {"elastic", "", "", "--strain 0.5", "0.5"},
      {"export-lammps", "--out", "", "", ""},
      {"load", "--out", "--path uniaxial --strain 1e-4", "--path uniaxial --strain 1e-4 --rate -1", "-1"},
  };
  return c;
}

std::string out_args(const Cmd& c, const CliDir& d) { return c.out_opt.empty() ? "" : " " + c.out_opt + " '" + d.file("out.file") + "'"; }

void expect_failed_cleanly(const CliResult& r, const CliDir& d, const std::string& must_name, const std::string& what) {
  EXPECT_NE(r.status, 0) << what << ": exit status 0\nstderr: " << r.err;
  EXPECT_NE(r.status, -1) << what << ": killed by a signal (crash)\nstderr: " << r.err;
  EXPECT_FALSE(r.err.empty()) << what << ": no message on stderr";
  EXPECT_NE(r.err.find(must_name), std::string::npos) << what << ": the message does not name '" << must_name
                                                      << "'\nstderr: " << r.err;
  EXPECT_FALSE(fs::exists(d.file("out.file"))) << what << ": an output file was left behind";
  for (const auto& e : fs::directory_iterator(d.path))
    EXPECT_EQ(e.path().filename().string().find("out.file"), std::string::npos)
        << what << ": a temporary output was left behind: " << e.path();
}

}  // namespace

TEST(CliErrors, SnapshotCommandsRefuseAMissingFile) {
  CliDir d;
  for (const auto& c : snapshot_commands()) {
    const CliResult r = d.run(c.name + " '" + d.file("missing.h5") + "' " + c.extra + out_args(c, d));
    expect_failed_cleanly(r, d, "missing.h5", c.name + " with a missing snapshot");
  }
}

TEST(CliErrors, SnapshotCommandsRefuseAFileThatIsNotHdf5) {
  CliDir d;
  const std::string bad = d.write("text.h5", "this is not an HDF5 file\n1 2 3\n");
  const std::string empty = d.write("empty.h5", "");
  for (const auto& c : snapshot_commands()) {
    for (const std::string& f : {bad, empty}) {
      const CliResult r = d.run(c.name + " '" + f + "' " + c.extra + out_args(c, d));
      expect_failed_cleanly(r, d, fs::path(f).filename().string(), c.name + " with " + f);
    }
  }
}

TEST(CliErrors, SnapshotCommandsRefuseADirectoryAsTheSnapshot) {
  CliDir d;
  fs::create_directories(d.file("adir.h5"));
  for (const auto& c : snapshot_commands()) {
    const CliResult r = d.run(c.name + " '" + d.file("adir.h5") + "' " + c.extra + out_args(c, d));
    expect_failed_cleanly(r, d, "adir.h5", c.name + " with a directory");
  }
}

TEST(CliErrors, EveryCommandRefusesAnUnknownOption) {
  CliDir d;
  const std::string snap = good_snapshot(d);
  const std::string cfg = d.write("c.toml", "");
  const std::string data = d.write("d.data", "t\n\n1 atoms\n1 atom types\n\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\n"
                                             "Atoms # sphere\n\n1 1 0.1 2000 0.5 0.5 0.5\n");
  for (const auto& c : snapshot_commands()) {
    const CliResult r = d.run(c.name + " '" + snap + "' " + c.extra + out_args(c, d) + " --no-such-option");
    expect_failed_cleanly(r, d, "--no-such-option", c.name + " --no-such-option");
  }
  for (const std::string& c : {"run", "sweep"}) {
    const CliResult r = d.run(c + " '" + cfg + "' --out '" + d.file("out.file") + "' --no-such-option");
    expect_failed_cleanly(r, d, "--no-such-option", c + " --no-such-option");
  }
  const CliResult r = d.run("import-lammps '" + data + "' --out '" + d.file("out.file") + "' --no-such-option");
  expect_failed_cleanly(r, d, "--no-such-option", "import-lammps --no-such-option");
  const CliResult u = d.run("no-such-command");
  EXPECT_NE(u.status, 0);
  EXPECT_NE(u.status, -1);
  EXPECT_FALSE(u.err.empty());
}

TEST(CliErrors, SnapshotCommandsRefuseABadOptionValue) {
  CliDir d;
  const std::string snap = good_snapshot(d);
  for (const auto& c : snapshot_commands()) {
    if (c.bad_args.empty()) continue;
    const CliResult r = d.run(c.name + " '" + snap + "' " + c.bad_args + out_args(c, d));
    expect_failed_cleanly(r, d, c.bad_text, c.name + " " + c.bad_args);
  }
  // an output in a directory that does not exist: named, nothing written
  for (const auto& c : snapshot_commands()) {
    if (c.out_opt.empty()) continue;
    const CliResult r = d.run(c.name + " '" + snap + "' " + c.extra + " " + c.out_opt + " '" + d.file("nodir/x.out") + "'");
    EXPECT_NE(r.status, 0) << c.name << " wrote into a missing directory\n" << r.err;
    EXPECT_NE(r.status, -1) << c.name << " crashed\n" << r.err;
    EXPECT_NE(r.err.find("nodir"), std::string::npos) << c.name << ": " << r.err;
    EXPECT_FALSE(fs::exists(d.file("nodir"))) << c.name;
  }
}

TEST(CliErrors, ImportLammpsRefusesMissingAndBrokenData) {
  CliDir d;
  const std::string out = d.file("out.file");
  expect_failed_cleanly(d.run("import-lammps '" + d.file("missing.data") + "' --out '" + out + "'"), d, "missing.data",
                        "import-lammps, missing file");
  const std::string broken = d.write("broken.data", "title\n\n3 atoms\n\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\n"
                                                    "Atoms # sphere\n\n1 1 0.1 2000 0.5 0.5 0.5\n");
  expect_failed_cleanly(d.run("import-lammps '" + broken + "' --out '" + out + "'"), d, "broken.data",
                        "import-lammps, 3 atoms announced, 1 given");
  const std::string h5 = good_snapshot(d);
  expect_failed_cleanly(d.run("import-lammps '" + h5 + "' --out '" + out + "'"), d, "good.h5",
                        "import-lammps given an HDF5 file");
  // a valid file whose title records no material, and no material options: refused, naming
  // what is missing, never the paper's values assumed
  const std::string plain = d.write("plain.data", "LAMMPS data file via write_data\n\n1 atoms\n1 atom types\n\n"
                                                  "0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\n"
                                                  "Atoms # sphere\n\n1 1 0.1 2000 0.5 0.5 0.5\n");
  expect_failed_cleanly(d.run("import-lammps '" + plain + "' --out '" + out + "'"), d, "--law",
                        "import-lammps without a material");
  expect_failed_cleanly(d.run("import-lammps '" + plain + "' --out '" + out + "' --law linear --stiffness 5e8"), d,
                        "viscosity", "import-lammps with only part of the material");
  expect_failed_cleanly(d.run("import-lammps '" + plain + "' --out '" + out + "' --law linear --stiffness -5 "
                              "--viscosity 1 --background-viscosity 0.1"),
                        d, "stiffness", "import-lammps with a negative stiffness");
  expect_failed_cleanly(d.run("import-lammps '" + plain + "' --out '" + out + "' --law nope"), d, "nope",
                        "import-lammps with an unknown law");
}

TEST(CliErrors, LammpsDeckRefusesMissingAndUnsupportedConfigurations) {
  CliDir d;
  const std::string out = d.file("out.file");
  expect_failed_cleanly(d.run("lammps-deck '" + d.file("missing.toml") + "' --out '" + out + "'"), d, "missing.toml",
                        "lammps-deck, missing config");
  const std::string hertz = d.write("hertz.toml", "[material]\nlaw = \"hertz\"\n");
  expect_failed_cleanly(d.run("lammps-deck '" + hertz + "' --out '" + out + "'"), d, "material.law",
                        "lammps-deck, the Hertz law");
  const std::string ok = d.write("ok.toml", "");
  expect_failed_cleanly(d.run("lammps-deck '" + ok + "' --out '" + out + "' --n-b 10"), d, "n_b",
                        "lammps-deck, r_B > r_A");
  expect_failed_cleanly(d.run("lammps-deck '" + ok + "' --out '" + out + "' --name 'a b'"), d, "name",
                        "lammps-deck, a bad name");
  expect_failed_cleanly(d.run("lammps-deck '" + ok + "' --out '" + out + "' --no-such-option"), d, "--no-such-option",
                        "lammps-deck --no-such-option");
  // and a good one writes the deck and its gas, and names them
  const CliResult r = d.run("lammps-deck '" + ok + "' --out '" + d.file("deck") + "' --n-b 400");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(d.file("deck/in.ok")));
  EXPECT_TRUE(fs::exists(d.file("deck/gas.data")));
  EXPECT_NE(r.out.find("\"particles\":1400"), std::string::npos) << r.out;
}

TEST(CliErrors, RunAndSweepRefuseMissingAndBadConfigurations) {
  CliDir d;
  const std::string out = d.file("out.file");
  for (const std::string& c : {"run", "sweep"}) {
    const CliResult m = d.run(c + " '" + d.file("missing.toml") + "' --out '" + out + "' --quiet");
    expect_failed_cleanly(m, d, "missing.toml", c + ", missing config");
    const std::string bad = d.write("bad.toml", "[mixture\nn_a = = 3\n");
    const CliResult b = d.run(c + " '" + bad + "' --out '" + out + "' --quiet");
    EXPECT_NE(b.status, 0) << c << " accepted a malformed TOML file\n" << b.err;
    EXPECT_NE(b.status, -1) << c << " crashed\n" << b.err;
    EXPECT_NE(b.err.find("bad.toml"), std::string::npos) << b.err;
    const std::string val = d.write("val.toml", "[mixture]\nn_a = -5\n[sweep]\nn_b = [10]\n");
    const CliResult v = d.run(c + " '" + val + "' --out '" + out + "' --quiet");
    EXPECT_NE(v.status, 0) << c << " accepted n_a = -5\n" << v.err;
    EXPECT_NE(v.err.find("n_a"), std::string::npos) << c << ": the message does not name the key\n" << v.err;
    // whatever the directory holds after a refused start, it holds no result
    EXPECT_FALSE(fs::exists(d.file("out.file/states.csv")));
    EXPECT_FALSE(fs::exists(d.file("out.file/run.json")));
    fs::remove_all(out);
  }
}
