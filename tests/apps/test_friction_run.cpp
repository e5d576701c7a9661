// `granmix run` with friction (material.friction = 0.1), interrupted after the preparation's and
// after the loading's checkpoint (the test hook GRANMIX_TEST_KILL_AFTER) and run again: the same
// states as an uninterrupted run, bit for bit, with their angular velocities and springs
// (docs/format.md /granmix/rotation, /granmix/contacts), the same p-V rows and states.csv.
#include <gtest/gtest.h>

#include <algorithm>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "granmix/snapshot_hdf5.hpp"
#include "support/cli_run.hpp"

namespace fs = std::filesystem;
using namespace granmix;

using granmix::testing::csv_without_timings;
using granmix::testing::run_granmix;
using granmix::testing::slurp;

namespace {

const char* kConfig =
    "[mixture]\nn_a = 120\nn_b = 6\n[material]\nfriction = 0.1\n[protocol]\nnu_states = [0.72, 0.80]\n"
    "remove_fines_state = false\nbulk_modulus_crosscheck = false\nrelax_method = \"damped\"\n";

bool same(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].x != b[i].x || a[i].y != b[i].y || a[i].z != b[i].z) return false;
  return true;
}

}  // namespace

TEST(FrictionRun, ResumedFromCheckpointsGivesTheStatesOfAnUninterruptedRunBitForBit) {
  const fs::path base = fs::temp_directory_path() / ("granmix_test_friction_run_" + std::to_string(::getpid()));
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path cfg = base / "run.toml";
  std::ofstream(cfg) << kConfig;
  const fs::path ref = base / "ref";
  ASSERT_EQ(run_granmix(cfg, ref), 0) << slurp(ref.string() + ".log");
  {
    // every state relaxed to the force tolerance, by a residual that counts the tangential forces
    // and torques (normal forces alone left a residual of ~0.75 <|f_c|> and ran to relax_max_tc),
    // and no column of a frictionless method (linear response, certificate, elastic tensor)
    std::ifstream in(ref / "states.csv");
    std::string header, line;
    std::getline(in, header);
    std::vector<std::string> cols;
    for (std::stringstream hs(header); std::getline(hs, line, ',');) cols.push_back(line);
    auto col = [&](const std::string& name) {
      const auto it = std::find(cols.begin(), cols.end(), name);
      return it == cols.end() ? -1 : int(it - cols.begin());
    };
    ASSERT_GE(col("relax_converged"), 0);
    ASSERT_GE(col("relax_force_ratio"), 0);
    EXPECT_EQ(col("K_linear"), -1);
    EXPECT_EQ(col("eq_passes"), -1);
    EXPECT_EQ(col("C11"), -1);
    int rows = 0;
    while (std::getline(in, line)) {
      std::vector<std::string> v;
      for (std::stringstream ls(line); std::getline(ls, header, ',');) v.push_back(header);
      EXPECT_EQ(v[col("relax_converged")], "1") << line;
      EXPECT_LT(std::stod(v[col("relax_force_ratio")]), 1e-6) << line;
      ++rows;
    }
    EXPECT_EQ(rows, 2);
  }
  for (const std::string at : {"prepared.h5", "unload_nu0.8000.h5"}) {
    const fs::path out = base / ("after_" + at);
    ASSERT_NE(run_granmix(cfg, out, "GRANMIX_TEST_KILL_AFTER=" + at), 0) << at << ": the hook did not stop the run";
    ASSERT_EQ(run_granmix(cfg, out), 0) << at << ": " << slurp(out.string() + ".log");
    EXPECT_EQ(csv_without_timings(out / "states.csv"), csv_without_timings(ref / "states.csv")) << at;
    EXPECT_EQ(slurp(out / "pv.csv"), slurp(ref / "pv.csv")) << at;
    for (const char* f : {"state_nu0.8000.h5", "state_nu0.7200.h5"}) {
      const Snapshot a = read_snapshot((out / f).string()), b = read_snapshot((ref / f).string());
      EXPECT_EQ(a.material.friction, 0.1);
      EXPECT_EQ(a.angular_velocity.size(), a.size()) << f;
      EXPECT_GT(a.contacts.size(), 50u) << f;  // the springs are stored
      EXPECT_TRUE(same(a.position, b.position)) << at << " " << f;
      EXPECT_TRUE(same(a.velocity, b.velocity)) << at << " " << f;
      EXPECT_TRUE(same(a.angular_velocity, b.angular_velocity)) << at << " " << f;
      ASSERT_EQ(a.contacts.size(), b.contacts.size()) << at << " " << f;
      for (std::size_t k = 0; k < a.contacts.size(); ++k) {
        EXPECT_EQ(a.contacts[k].i, b.contacts[k].i);
        EXPECT_EQ(a.contacts[k].j, b.contacts[k].j);
        EXPECT_TRUE(same({a.contacts[k].xi}, {b.contacts[k].xi})) << at << " " << f << " contact " << k;
      }
    }
  }
  fs::remove_all(base);
}
