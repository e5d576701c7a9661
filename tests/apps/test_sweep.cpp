// `granmix sweep` end to end through the real binary: a small grid runs on two processes into
// one states.csv; a rerun recomputes nothing; a run killed in the middle (the test hook
// GRANMIX_TEST_KILL_AFTER: the run SIGKILLs itself right after writing the named checkpoint)
// leaves no half-written result and the same command finishes it; --combine-only starts
// nothing; a run directory of another configuration is refused naming the keys, or with
// --rerun-changed moved aside and run again; an --out in use is refused; an --out named like
// an option works.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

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

int sweep(const fs::path& cfg, const fs::path& out, const std::string& extra = "", const std::string& env = "") {
  const std::string cmd = env + " " + GRANMIX_EXE + " sweep " + cfg.string() + " --out=" + out.string() +
                          " --quiet " + extra + " > " + (out.parent_path() / "sweep.log").string() + " 2>&1";
  return std::system(cmd.c_str());
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), {});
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

  // the recomputed run dies (SIGKILL, no chance to clean up) right after its unloading
  fs::remove_all(out / "runs" / "nb12_seed1");
  EXPECT_NE(sweep(cfg, out, "", "GRANMIX_TEST_KILL_AFTER=unloaded.json"), 0) << "the sweep reports the failed run";
  EXPECT_TRUE(fs::exists(out / "runs" / "nb12_seed1" / "checkpoint" / "unloaded.json"));
  EXPECT_FALSE(fs::exists(done12)) << "no result of a run that did not finish";
  EXPECT_FALSE(fs::exists(out / "runs" / "nb12_seed1" / "state_nu0.8000.json"));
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

TEST(Sweep, ARunOfAnotherConfigurationIsRefusedNamingTheKeysOrRerunAside) {
  const fs::path base = fs::temp_directory_path() / "granmix_test_sweep_changed";
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path out = base / "out";
  const fs::path cfg = write_config(base, "grid.toml", "[6]");
  ASSERT_EQ(sweep(cfg, out), 0) << slurp(base / "sweep.log");
  const fs::path run6 = out / "runs" / "nb6_seed1";
  const std::string table = slurp(out / "states.csv");

  // the same grid with another stiffness and other states: not the finished run
  const fs::path changed = base / "changed.toml";
  {
    std::string text = kGrid;
    text.replace(text.find("nu_states = [0.80]"), 18, "nu_states = [0.78]");
    std::ofstream(changed) << text << "n_b = [6]\n[material]\nstiffness = 1e9\n";
  }
  EXPECT_NE(sweep(changed, out), 0);
  std::string log = slurp(base / "sweep.log");
  EXPECT_NE(log.find(run6.string()), std::string::npos) << log;
  EXPECT_NE(log.find("material.stiffness: 5e+08 -> 1e+09"), std::string::npos) << log;
  EXPECT_NE(log.find("protocol.nu_states: [0.8] -> [0.78]"), std::string::npos) << log;
  EXPECT_NE(log.find("--rerun-changed"), std::string::npos) << log;
  EXPECT_EQ(slurp(out / "states.csv"), table) << "the old table is not given as the new one";
  EXPECT_NE(sweep(changed, out, "--combine-only"), 0);
  EXPECT_NE(slurp(base / "sweep.log").find("material.stiffness"), std::string::npos);
  EXPECT_EQ(slurp(out / "states.csv"), table);

  // --rerun-changed: the old run is kept under another name, the slot computed again
  ASSERT_EQ(sweep(changed, out, "--rerun-changed"), 0) << slurp(base / "sweep.log");
  int stale = 0;
  for (const auto& e : fs::directory_iterator(out / "runs"))
    if (e.path().filename().string().rfind("nb6_seed1.stale-", 0) == 0) {
      ++stale;
      EXPECT_TRUE(fs::exists(e.path() / "state_nu0.8000.json")) << "moved, not deleted";
    }
  EXPECT_EQ(stale, 1);
  const auto rows = read_rows_csv((out / "states.csv").string());
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_NEAR(rows[0]["nu"].get<double>(), 0.78, 1e-9);
  EXPECT_EQ(sweep(changed, out), 0) << "now finished: " << slurp(base / "sweep.log");

  // a foreign run directory (another n_b) at a grid slot is not tabled by --combine-only
  const fs::path two = base / "two.toml";
  {
    std::string text = kGrid;
    text.replace(text.find("nu_states = [0.80]"), 18, "nu_states = [0.78]");
    std::ofstream(two) << text << "n_b = [6, 12]\n[material]\nstiffness = 1e9\n";
  }
  fs::copy(run6, out / "runs" / "nb12_seed1", fs::copy_options::recursive);
  EXPECT_NE(sweep(two, out, "--combine-only"), 0);
  log = slurp(base / "sweep.log");
  EXPECT_NE(log.find((out / "runs" / "nb12_seed1").string() + ": mixture.n_b: 6 -> 12"), std::string::npos) << log;
  EXPECT_EQ(read_rows_csv((out / "states.csv").string()).size(), 1u);
  fs::remove_all(base);
}

TEST(Sweep, AnOutputDirectoryInUseIsRefusedAndADashNameWorks) {
  const fs::path base = fs::temp_directory_path() / "granmix_test_sweep_lock";
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path cfg = write_config(base, "grid.toml", "[6]");
  // an --out whose name starts with '-': the child runs get absolute paths and --out=
  const std::string cmd = "cd " + base.string() + " && " + GRANMIX_EXE + " sweep grid.toml --out=-dash --quiet > " +
                          (base / "sweep.log").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(base / "sweep.log");
  EXPECT_EQ(read_rows_csv((base / "-dash" / "states.csv").string()).size(), 1u);
  // another process holds the lock of OUT
  const fs::path out = base / "-dash";
  const int fd = ::open((out / ".lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const std::string me = std::to_string(::getpid()) + "\n";
  ASSERT_EQ(::ftruncate(fd, 0), 0);
  ASSERT_EQ(::pwrite(fd, me.data(), me.size(), 0), ssize_t(me.size()));
  fs::remove_all(out / "runs" / "nb6_seed1");
  EXPECT_NE(sweep(cfg, out), 0);
  const std::string log = slurp(base / "sweep.log");
  EXPECT_NE(log.find("is in use by pid " + std::to_string(::getpid())), std::string::npos) << log;
  EXPECT_FALSE(fs::exists(out / "runs" / "nb6_seed1")) << "nothing computed";
  ::close(fd);
  // a run of the sweep takes its own directory's lock
  fs::create_directories(out / "runs" / "nb6_seed1");
  const int run_fd = ::open((out / "runs" / "nb6_seed1" / ".lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(run_fd, 0);
  ASSERT_EQ(::flock(run_fd, LOCK_EX | LOCK_NB), 0);
  ASSERT_EQ(::pwrite(run_fd, me.data(), me.size(), 0), ssize_t(me.size()));
  EXPECT_NE(sweep(cfg, out), 0);
  EXPECT_NE(slurp(out / "runs" / "nb6_seed1" / "log.txt").find("is in use by pid " + std::to_string(::getpid())),
            std::string::npos)
      << slurp(out / "runs" / "nb6_seed1" / "log.txt");
  EXPECT_FALSE(fs::exists(out / "runs" / "nb6_seed1" / "checkpoint"));
  ::close(run_fd);
  ASSERT_EQ(sweep(cfg, out), 0) << slurp(base / "sweep.log");
  fs::remove_all(base);
}
