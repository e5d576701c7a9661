// The conventions of the granmix command line, through the real binary: exit status 0 for
// success, --help and --version, 1 for an error while running, 2 for a usage error; every error
// one message after "granmix: error: "; an unknown command named in its error; --help showing
// the defaults; numbers in messages written with %g.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "apps/cli.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "support/packing.hpp"

using granmix::testing::CliDir;
using granmix::testing::CliResult;

namespace {

constexpr const char* kPrefix = "granmix: error: ";

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

/// Exit `status`, stderr beginning with the prefix and naming every one of `names`.
void expect_error(const CliResult& r, int status, const std::vector<std::string>& names, const std::string& what) {
  EXPECT_EQ(r.status, status) << what << "\nstderr: " << r.err;
  EXPECT_TRUE(starts_with(r.err, kPrefix)) << what << ": stderr does not start with '" << kPrefix << "'\n" << r.err;
  for (const auto& n : names) EXPECT_NE(r.err.find(n), std::string::npos) << what << ": does not name '" << n << "'\n" << r.err;
}

std::string lattice(const CliDir& d, const std::string& name, bool displaced) {
  granmix::Snapshot s = granmix::testing::simple_cubic_lattice();
  if (displaced) s.position[0].x += 0.002 * s.radius[0];  // out of balance: the certificate fails on the residual
  const std::string p = d.file(name);
  granmix::write_snapshot(p, s);
  return p;
}

}  // namespace

TEST(CliConventions, AnUnknownCommandIsNamedAndExitsTwo) {
  CliDir d;
  const CliResult r = d.run("no-such-command --out x");
  expect_error(r, 2, {"unknown command 'no-such-command'", "run", "sweep", "analyze"}, "granmix no-such-command");
  const CliResult n = d.run("");
  expect_error(n, 2, {"no command given", "run"}, "granmix (no command)");
}

TEST(CliConventions, UsageErrorsExitTwoWithTheErrorPrefix) {
  CliDir d;
  const std::string snap = lattice(d, "good.h5", false);
  const std::string cfg = d.write("c.toml", "");
  struct Case {
    std::string args, must_name;
  };
  const std::vector<Case> cases{
      {"analyze '" + snap + "' --no-such-option", "--no-such-option"},    // unknown option
      {"contacts '" + snap + "' --detector nope", "nope"},                  // value not among the choices
      {"pores '" + snap + "' --bins 0", "--bins"},                          // value out of range
      {"step '" + snap + "' --steps 10 --dt-fraction 0.5", "0.5"},          // the command's own check
      {"analyze", "snapshot"},                                              // missing positional argument
      {"step '" + snap + "'", "--steps"},                                   // missing required option
      {"run '" + cfg + "'", "--out"},                                       // missing required option
      {"config", "either --list or a configuration file"},                 // checked by the command
      {"analyze '" + snap + "' extra-argument", "extra-argument"},          // one argument too many
  };
  for (const auto& c : cases) {
    const CliResult r = d.run(c.args);
    expect_error(r, 2, {c.must_name}, "granmix " + c.args);
    EXPECT_NE(r.err.find("--help"), std::string::npos) << "granmix " << c.args << ": no hint at --help\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << "granmix " << c.args << ": printed on stdout: " << r.out;
  }
  // the command's name in an option error, so that a script's log says which call was wrong
  const CliResult named = d.run("pores '" + snap + "' --bins 0");
  EXPECT_NE(named.err.find("pores"), std::string::npos) << named.err;
}

TEST(CliConventions, RuntimeErrorsExitOneWithTheErrorPrefix) {
  CliDir d;
  const CliResult r = d.run("analyze '" + d.file("missing.h5") + "'");
  expect_error(r, 1, {"missing.h5"}, "analyze of a missing file");
  const CliResult c = d.run("run '" + d.file("missing.toml") + "' --out '" + d.file("out") + "'");
  expect_error(c, 1, {"missing.toml"}, "run of a missing configuration");
}

TEST(CliConventions, HelpAndVersionExitZero) {
  CliDir d;
  for (const std::string args : {"--help", "--version", "run --help", "certify --help"}) {
    const CliResult r = d.run(args);
    EXPECT_EQ(r.status, 0) << args << "\n" << r.err;
    EXPECT_FALSE(r.out.empty()) << args;
    EXPECT_TRUE(r.err.empty()) << args << ": " << r.err;
  }
}

TEST(CliConventions, HelpShowsTheDefaults) {
  CliDir d;
  struct Case {
    std::string command;
    std::vector<std::string> defaults;  // each as CLI11 shows a default: TYPE=value
  };
  const std::vector<Case> cases{
      {"analyze", {"=hgrid", "=4"}},                      // --contacts-detector, --min-contacts
      {"contacts", {"=hgrid"}},                            // --detector
      {"step", {"=hgrid", "=0.4", "=0.02"}},             // --detector, --skin, --dt-fraction
      {"pores", {"=all", "=20"}},                         // --species, --bins
      {"certify", {"=1e-06", "=0.001", "=auto"}},        // --residual-tol, --correction-tol, --linear-solver
      {"modulus", {"=both"}},                              // --method
      {"elastic", {"=linear", "=auto"}},                  // --method, --linear-solver
  };
  for (const auto& c : cases) {
    const CliResult r = d.run(c.command + " --help");
    ASSERT_EQ(r.status, 0) << c.command << " --help\n" << r.err;
    for (const auto& x : c.defaults)
      EXPECT_NE(r.out.find(x), std::string::npos) << c.command << " --help does not show the default " << x << "\n" << r.out;
  }
}

TEST(CliConventions, NumbersInMessagesAreWrittenWithPercentG) {
  CliDir d;
  const std::string off = lattice(d, "off.h5", true);
  // std::to_string would write the tolerance 1e-7 as "0.000000"
  const CliResult r = d.run("certify '" + off + "' --residual-tol 1e-7 --no-modulus --strict");
  expect_error(r, 1, {"does not pass the equilibrium certificate", "tolerance 1e-07"}, "certify --strict");
  EXPECT_EQ(r.err.find("0.000000"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("0.000000"), std::string::npos) << r.out;
}
