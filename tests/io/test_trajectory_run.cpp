// `granmix run` with output.trajectory_every: the trajectory of an uninterrupted run has frames
// from the gas to the end of the unloading, and a run interrupted at a checkpoint (the test
// hook GRANMIX_TEST_KILL_AFTER) and resumed has the same frames, bit for bit, none twice.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/cli_run.hpp"
#include "granmix/trajectory.hpp"

namespace fs = std::filesystem;

using granmix::testing::run_granmix;
using granmix::testing::slurp;

namespace {

const char* kConfig =
    "[mixture]\nn_a = 120\nn_b = 6\n[protocol]\nnu_states = [0.80]\nremove_fines_state = false\n"
    "bulk_modulus_crosscheck = false\n[output]\ntrajectory_every = 200\n";

std::vector<double> positions(const fs::path& h5) {
  const hid_t f = H5Fopen(h5.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << h5;
  const hid_t d = H5Dopen2(f, "/particles/trajectory/position/value", H5P_DEFAULT);
  const hid_t sp = H5Dget_space(d);
  std::vector<double> v(H5Sget_simple_extent_npoints(sp));
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}

}  // namespace

TEST(TrajectoryRun, ResumedRunContinuesTheTrajectoryWithoutDuplicates) {
  const fs::path base = fs::temp_directory_path() / ("granmix_test_trajectory_run_" + std::to_string(::getpid()));
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path cfg = base / "run.toml";
  std::ofstream(cfg) << kConfig;
  const fs::path ref = base / "ref";
  ASSERT_EQ(run_granmix(cfg, ref), 0) << slurp(ref.string() + ".log");
  const auto times = granmix::trajectory_frame_times((ref / "trajectory.h5").string());
  ASSERT_GE(times.size(), 10u);
  EXPECT_LT(times.front(), times[1] / 10);  // the gas, at the first p-V sample (after one step)
  for (std::size_t k = 1; k < times.size(); ++k) EXPECT_GT(times[k], times[k - 1]) << k;
  EXPECT_TRUE(fs::exists(ref / "trajectory.xdmf"));
  EXPECT_TRUE(fs::exists(ref / "trajectory_box.xdmf"));
  const auto ref_pos = positions(ref / "trajectory.h5");
  // killed during the loading/unloading (after a captured state) and after the preparation:
  // the resumed run restarts that stage from its checkpoint and records its frames again
  for (const std::string at : {"unload_nu0.8000.h5", "prepared.h5"}) {
    const fs::path out = base / ("after_" + at);
    ASSERT_NE(run_granmix(cfg, out, "GRANMIX_TEST_KILL_AFTER=" + at), 0) << at;
    const auto partial = granmix::trajectory_frame_times((out / "trajectory.h5").string());
    EXPECT_GT(partial.size(), 1u) << at << ": frames recorded before the kill";
    EXPECT_LT(partial.size(), times.size()) << at;
    ASSERT_EQ(run_granmix(cfg, out), 0) << at << ": " << slurp(out.string() + ".log");
    EXPECT_EQ(granmix::trajectory_frame_times((out / "trajectory.h5").string()), times) << at;
    EXPECT_EQ(positions(out / "trajectory.h5"), ref_pos) << at;
    EXPECT_EQ(slurp(out / "trajectory.xdmf"), slurp(ref / "trajectory.xdmf")) << at;
  }
  fs::remove_all(base);
}
