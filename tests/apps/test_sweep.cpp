// `granmix sweep` end to end through the real binary: a small grid runs on two processes into
// one states.csv; a rerun recomputes nothing; a sweep killed at an arbitrary moment leaves no
// half-written result and the same command finishes it; --combine-only starts nothing.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "granmix/run.hpp"

namespace fs = std::filesystem;
using namespace granmix;

namespace {

const char* kGrid =
    "[mixture]\nn_a = 120\n[protocol]\nnu_states = [0.80]\nremove_fines_state = false\nrelax_max_tc = 3000\n"
    "bulk_modulus_crosscheck = false\n[sweep]\nseeds = [1]\njobs = 2\n";

fs::path write_config(const fs::path& dir, const std::string& name, const std::string& n_b) {
  const fs::path p = dir / name;
  std::ofstream(p) << kGrid << "n_b = " << n_b << "\n";
  return p;
}

int sweep(const fs::path& cfg, const fs::path& out, const std::string& extra = "") {
  const std::string cmd = std::string(GRANMIX_EXE) + " sweep " + cfg.string() + " --out " + out.string() + " --quiet " +
                          extra + " > " + (out.parent_path() / "sweep.log").string() + " 2>&1";
  return std::system(cmd.c_str());
}

std::size_t rows_in(const fs::path& csv) { return fs::exists(csv) ? read_rows_csv(csv.string()).size() : 0; }

}  // namespace

TEST(Sweep, GridRunsOnceResumesAfterAKillAndCombinesOnly) {
  const fs::path base = fs::temp_directory_path() / "granmix_test_sweep";
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path out = base / "out";
  const fs::path cfg = write_config(base, "grid.toml", "[6, 12]");

  ASSERT_EQ(sweep(cfg, out), 0) << "see " << (base / "sweep.log");
  EXPECT_EQ(rows_in(out / "states.csv"), 2u) << "one state per run, both runs combined";
  const fs::path done6 = out / "runs" / "nb6_seed1" / "states.csv", done12 = out / "runs" / "nb12_seed1" / "states.csv";
  ASSERT_TRUE(fs::exists(done6));
  ASSERT_TRUE(fs::exists(done12));
  const auto t6 = fs::last_write_time(done6);

  // the same command again: nothing is recomputed
  ASSERT_EQ(sweep(cfg, out), 0);
  EXPECT_EQ(fs::last_write_time(done6), t6);
  EXPECT_EQ(rows_in(out / "states.csv"), 2u);

  // kill the sweep (SIGKILL, no chance to clean up) while it recomputes a deleted run
  fs::remove_all(out / "runs" / "nb12_seed1");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::execl(GRANMIX_EXE, GRANMIX_EXE, "sweep", cfg.c_str(), "--out", out.c_str(), "--quiet", (char*)nullptr);
    ::_exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the child run dies with its parent
  // a result file is either absent or complete, never half written
  if (fs::exists(done12)) {
    EXPECT_EQ(rows_in(done12), 1u);
  }
  EXPECT_EQ(fs::last_write_time(done6), t6) << "finished work is kept";
  ASSERT_EQ(sweep(cfg, out), 0);
  EXPECT_EQ(rows_in(done12), 1u);
  EXPECT_EQ(rows_in(out / "states.csv"), 2u);

  // --combine-only on a larger grid: combines the finished runs, starts none
  const fs::path bigger = write_config(base, "bigger.toml", "[6, 12, 24]");
  ASSERT_EQ(sweep(bigger, out, "--combine-only"), 0);
  EXPECT_FALSE(fs::exists(out / "runs" / "nb24_seed1" / "states.csv"));
  EXPECT_FALSE(fs::exists(out / "runs" / "nb24_seed1")) << "no run started";
  EXPECT_EQ(rows_in(out / "states.csv"), 2u);
  EXPECT_EQ(fs::last_write_time(done6), t6);
  fs::remove_all(base);
}
