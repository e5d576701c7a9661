// Every command that chooses a contact detector takes every detector make_detector knows
// (detector_names()), through the real binary, and lists them all in its help.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "apps/cli.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/detector.hpp"
#include "granmix/snapshot.hpp"
#include "support/packing.hpp"

using namespace granmix;
using granmix::testing::CliDir;
using granmix::testing::CliResult;

TEST(CliDetectors, EveryDetectorOptionTakesEveryDetector) {
  CliDir d;
  const std::string snap = d.file("good.h5");
  write_snapshot(snap, granmix::testing::simple_cubic_lattice());
  struct Use {
    std::string command, option, extra;
  };
  const std::vector<Use> uses{{"contacts", "--detector", ""},
                              {"analyze", "--contacts-detector", ""},
                              {"step", "--detector", "--steps 5"},
                              {"certify", "--detector", "--no-modulus"}};
  for (const auto& u : uses) {
    const CliResult help = d.run(u.command + " --help");
    if (u.command == "certify" && help.status != 0) continue;  // a build without SUNDIALS has no certify
    ASSERT_EQ(help.status, 0) << u.command << " --help\n" << help.err;
    for (const auto& name : detector_names()) {
      EXPECT_NE(help.out.find(name), std::string::npos) << u.command << " --help does not list " << name;
      const CliResult r = d.run(u.command + " '" + snap + "' " + u.option + " " + name + " " + u.extra);
      EXPECT_EQ(r.status, 0) << u.command << " " << u.option << " " << name << "\nstderr: " << r.err;
    }
  }
}
