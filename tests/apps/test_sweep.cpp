// `granmix sweep` end to end through the real binary: a small grid runs on two processes into
// one states.csv; a rerun recomputes nothing; a run killed in the middle (the test hook
// GRANMIX_TEST_KILL_AFTER: the run SIGKILLs itself right after writing the named checkpoint)
// leaves no half-written result and the same command finishes it; --combine-only starts
// nothing; a run directory of another configuration is refused naming the keys, or with
// --rerun-changed moved aside and run again; an --out in use is refused; an --out named like
// an option works. The grid points one at a time (--list, --point I: the tasks of a Slurm job
// array): a point's run equals the whole sweep's; a point killed in the middle (its child, or
// the --point process itself, like scancel or a lost node) resumes to the result of an
// uninterrupted run; a second --point of the same index while the first runs is refused without
// touching it; the sweep shows its runs' progress; a sweep without [sweep] is refused.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "apps/cli.hpp"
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

namespace {

/// The rows of two states.csv are the same results: every column but the wall times
/// (*_seconds) holds the same value.
void expect_same_results(const fs::path& a, const fs::path& b) {
  const auto ra = read_rows_csv(a.string()), rb = read_rows_csv(b.string());
  ASSERT_EQ(ra.size(), rb.size()) << a << " " << b;
  ASSERT_FALSE(ra.empty());
  for (std::size_t i = 0; i < ra.size(); ++i) {
    std::size_t compared = 0;
    for (const auto& [k, v] : ra[i].items()) {
      if (k.size() > 8 && k.compare(k.size() - 8, 8, "_seconds") == 0) continue;  // wall times
      ASSERT_TRUE(rb[i].contains(k)) << k;
      const bool both_nan = v.is_number() && rb[i][k].is_number() && std::isnan(v.get<double>()) &&
                            std::isnan(rb[i][k].get<double>());
      if (!both_nan) EXPECT_EQ(v, rb[i][k]) << "row " << i << " column " << k;
      ++compared;
    }
    EXPECT_GT(compared, 30u) << "the rows hold the results";
    EXPECT_EQ(ra[i].size(), rb[i].size());
  }
}

/// Whether another process holds the flock of DIR/.lock.
bool locked(const fs::path& dir) {
  const int fd = ::open((dir / ".lock").c_str(), O_RDWR);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_EX | LOCK_NB) != 0;
  ::close(fd);
  return held;
}

/// Starts `granmix sweep ARGS...` in the background (stdout and stderr to LOG); returns its pid.
pid_t start_granmix(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, STDOUT_FILENO);
    ::dup2(fd, STDERR_FILENO);
    std::vector<char*> argv{const_cast<char*>(GRANMIX_EXE), const_cast<char*>("sweep")};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(GRANMIX_EXE, argv.data());
    ::_exit(127);
  }
  return pid;
}

/// Waits (at most ~60 s) until `ready` holds; false if it never did.
template <class F>
bool wait_for(F ready) {
  for (int k = 0; k < 12000; ++k) {
    if (ready()) return true;
    ::usleep(5000);
  }
  return false;
}

/// The pid recorded in DIR/.lock (the process that holds it).
pid_t lock_holder(const fs::path& dir) { return pid_t(std::stol(slurp(dir / ".lock"))); }

const char* kPoints =
    "[mixture]\nn_a = 120\n[protocol]\nnu_states = [0.80]\nremove_fines_state = false\nrelax_max_tc = 3000\n"
    "bulk_modulus_crosscheck = false\n[sweep]\nn_b = [6]\nseeds = [1, 2]\njobs = 2\n";

}  // namespace

TEST(SweepPoint, ListThenEachPointAloneThenCombineEqualsTheWholeSweep) {
  granmix::testing::CliDir d;
  d.write("grid.toml", kPoints);
  auto list = d.run("sweep grid.toml --out pts --list");
  ASSERT_EQ(list.status, 0) << list.err;
  EXPECT_EQ(list.out,
            "0 pts/runs/nb6_seed1 n_b=6 seed=1 status=todo\n"
            "1 pts/runs/nb6_seed2 n_b=6 seed=2 status=todo\n");
  EXPECT_FALSE(fs::exists(d.path / "pts")) << "--list writes nothing";

  auto one = d.run("sweep grid.toml --out pts --point 1 --quiet");
  ASSERT_EQ(one.status, 0) << one.err;
  EXPECT_TRUE(fs::exists(d.path / "pts/runs/nb6_seed2/states.csv"));
  EXPECT_FALSE(fs::exists(d.path / "pts/runs/nb6_seed1")) << "only the point asked for";
  EXPECT_FALSE(fs::exists(d.path / "pts/states.csv")) << "a point does not combine";
  EXPECT_FALSE(fs::exists(d.path / "pts/.lock")) << "a point takes no lock on OUT";
  EXPECT_NE(one.out.find("\"states\":1"), std::string::npos) << one.out;
  list = d.run("sweep grid.toml --out pts --list");
  EXPECT_NE(list.out.find("1 pts/runs/nb6_seed2 n_b=6 seed=2 status=finished\n"), std::string::npos) << list.out;

  // an index outside the grid: named, nothing written
  auto bad = d.run("sweep grid.toml --out other --point 2");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.err.find("--point 2: the grid of [sweep] has 2 runs, numbered 0 to 1"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(d.path / "other"));
  EXPECT_NE(d.run("sweep grid.toml --out pts --point 0 --combine-only").status, 0) << "--point runs, --combine-only does not";

  // the combine step names the missing point, then tables both
  auto partial = d.run("sweep grid.toml --out pts --combine-only");
  ASSERT_EQ(partial.status, 0) << partial.err;
  EXPECT_NE(partial.err.find("1 of 2 runs not finished, left out of states.csv: --point 0 "), std::string::npos)
      << partial.err;
  EXPECT_EQ(rows_in(d.path / "pts/states.csv"), 1u);
  ASSERT_EQ(d.run("sweep grid.toml --out pts --point 0 --quiet").status, 0);
  const auto t1 = fs::last_write_time(d.path / "pts/runs/nb6_seed2/states.csv");
  auto again = d.run("sweep grid.toml --out pts --point 1 --quiet");
  ASSERT_EQ(again.status, 0);
  EXPECT_NE(again.err.find("is finished: nothing to do"), std::string::npos) << again.err;
  EXPECT_EQ(fs::last_write_time(d.path / "pts/runs/nb6_seed2/states.csv"), t1);
  ASSERT_EQ(d.run("sweep grid.toml --out pts --combine-only").status, 0);
  ASSERT_EQ(d.run("sweep grid.toml --out whole --quiet").status, 0);
  expect_same_results(d.path / "pts/states.csv", d.path / "whole/states.csv");
}

TEST(SweepPoint, AKilledPointResumesToTheResultOfAnUninterruptedRunAndASecondOneIsRefused) {
  granmix::testing::CliDir d;
  const fs::path cfg = d.write("grid.toml", kPoints);
  ASSERT_EQ(d.run("sweep grid.toml --out ref --point 0 --quiet").status, 0);
  const fs::path ref = d.path / "ref/runs/nb6_seed1/states.csv";
  const fs::path out = d.path / "out", run = out / "runs/nb6_seed1";

  // the run dies (SIGKILL, no clean-up) right after its unloading: --point fails, saying so
  EXPECT_NE(sweep(cfg, out, "--point 0", "GRANMIX_TEST_KILL_AFTER=unloaded.json"), 0);
  EXPECT_NE(slurp(d.path / "sweep.log").find("--point 0 (" + run.string() + ") failed"), std::string::npos)
      << slurp(d.path / "sweep.log");
  EXPECT_TRUE(fs::exists(run / "checkpoint/unloaded.json"));
  EXPECT_FALSE(fs::exists(run / "states.csv"));
  const auto unloaded_time = fs::last_write_time(run / "checkpoint/unloaded.json");
  ASSERT_EQ(sweep(cfg, out, "--point 0"), 0) << slurp(d.path / "sweep.log");
  EXPECT_EQ(fs::last_write_time(run / "checkpoint/unloaded.json"), unloaded_time) << "resumed, not recomputed";
  expect_same_results(run / "states.csv", ref);

  // the --point process itself is killed (scancel, a lost node) while its run works: the run
  // goes with it (PR_SET_PDEATHSIG), and the same command resumes it. The run is stopped
  // (SIGSTOP) right after its preparation so that the kill lands in the middle of it.
  fs::remove_all(out);
  const pid_t point = start_granmix({cfg.string(), "--out=" + out.string(), "--point", "0"}, d.path / "point.log");
  ASSERT_TRUE(wait_for([&] { return fs::exists(run / "checkpoint/prepared.h5"); })) << slurp(d.path / "point.log");
  const pid_t child = lock_holder(run);
  struct Reaper {  // a failed assertion below leaves no process behind, stopped or running
    pid_t point, child;
    bool point_waited = false;
    ~Reaper() {
      ::kill(child, SIGKILL);
      if (!point_waited) {
        ::kill(point, SIGKILL);
        ::waitpid(point, nullptr, 0);
      }
    }
  } reaper{point, child};
  ASSERT_NE(child, point) << "the run is a child process holding its directory's lock";
  ASSERT_EQ(::kill(child, SIGSTOP), 0);
  ASSERT_FALSE(fs::exists(run / "states.csv")) << "stopped in the middle of the run";

  // a second --point 0 while the first holds the point: refused, the run left as it is
  const auto before = fs::last_write_time(run / "checkpoint/prepared.h5");
  auto second = d.run("sweep grid.toml --out out --point 0 --quiet");
  EXPECT_NE(second.status, 0);
  EXPECT_NE(slurp(run / "log.txt").find("is in use by pid " + std::to_string(child)), std::string::npos)
      << slurp(run / "log.txt");
  EXPECT_NE(second.err.find("--point 0"), std::string::npos) << second.err;
  EXPECT_EQ(fs::last_write_time(run / "checkpoint/prepared.h5"), before);

  ASSERT_EQ(::kill(point, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(point, &status, 0), point);
  reaper.point_waited = true;
  ::kill(child, SIGCONT);  // it takes the pending SIGTERM of its parent's death
  ASSERT_TRUE(wait_for([&] { return !locked(run); })) << "the run ended with its --point";
  EXPECT_FALSE(fs::exists(run / "states.csv"));
  EXPECT_TRUE(fs::exists(run / "checkpoint/prepared.h5")) << "finished work is kept";

  ASSERT_EQ(sweep(cfg, out, "--point 0"), 0) << slurp(d.path / "sweep.log");
  EXPECT_EQ(fs::last_write_time(run / "checkpoint/prepared.h5"), before) << "the preparation is not recomputed";
  expect_same_results(run / "states.csv", ref);
}

TEST(Sweep, ShowsEachRunningJobsStageNuAndEta) {
  granmix::testing::CliDir d;
  d.write("grid.toml", kPoints);
  auto r = d.run("sweep grid.toml --out out");
  ASSERT_EQ(r.status, 0) << r.err;
  // not a terminal: a line per event, each naming the run directory
  for (const char* want : {"sweep: [0] runs/nb6_seed1 (n_b=6 seed=1) started", "sweep: [1] runs/nb6_seed2 (n_b=6 seed=2) started",
                           "sweep: [0] runs/nb6_seed1 (n_b=6 seed=1) finished", "sweep: [1] runs/nb6_seed2 (n_b=6 seed=2) finished"})
    EXPECT_NE(r.err.find(want), std::string::npos) << want << "\n" << r.err;
  // at least one stage line of the first run with its nu and ETA: which stages are caught
  // between two reads (every 200 ms) depends on the machine's speed
  std::size_t stage_lines = 0;
  for (std::size_t at = r.err.find("sweep: [0] runs/nb6_seed1 "); at != std::string::npos;
       at = r.err.find("sweep: [0] runs/nb6_seed1 ", at + 1)) {
    const std::string rest = r.err.substr(at, r.err.find('\n', at) - at);
    if (rest.find(" nu=0.") != std::string::npos && rest.find("stage ETA ") != std::string::npos) ++stage_lines;
  }
  EXPECT_GE(stage_lines, 1u) << r.err;
  // the file each run writes its progress to: the last stage it reported
  const auto j = nlohmann::json::parse(slurp(d.path / "out/runs/nb6_seed1/progress.json"));
  EXPECT_EQ(j["stage"].get<std::string>().rfind("relax", 0), 0u) << j.dump();
  EXPECT_GT(j["nu"].get<double>(), 0.7);
  // --quiet: only the lines of finished runs
  fs::remove_all(d.path / "out/runs/nb6_seed2");
  r = d.run("sweep grid.toml --out out --quiet");
  ASSERT_EQ(r.status, 0);
  EXPECT_EQ(r.err.find("started"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("runs/nb6_seed2 (n_b=6 seed=2) finished"), std::string::npos) << r.err;
}

TEST(Sweep, AConfigurationWithoutASweepSectionIsRefused) {
  granmix::testing::CliDir d;
  d.write("run.toml", "[mixture]\nn_a = 120\nn_b = 6\n");
  for (const char* args : {"sweep run.toml --out out", "sweep run.toml --out out --list", "sweep run.toml --out out --point 0",
                           "sweep run.toml --out out --combine-only"}) {
    auto r = d.run(args);
    EXPECT_NE(r.status, 0) << args;
    EXPECT_NE(r.err.find("run.toml: [sweep]: missing: granmix sweep needs a [sweep] table with the grid"),
              std::string::npos)
        << args << ": " << r.err;
    EXPECT_FALSE(fs::exists(d.path / "out")) << args;
  }
  d.write("seeds.toml", "[mixture]\nn_a = 120\n[sweep]\nseeds = [1, 2]\n");
  auto r = d.run("sweep seeds.toml --out out --list");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("sweep.n_b: missing"), std::string::npos) << r.err;
}

namespace {

// A grid over a key other than n_b: X_S at delta = 0.5 (n_b = round(phi 120 / 0.125) = 20, 40).
const char* kKeyGrid =
    "[mixture]\nn_a = 120\nsize_ratio = 0.5\n[protocol]\nnu_states = [0.80]\nremove_fines_state = false\n"
    "relax_max_tc = 3000\nbulk_modulus_crosscheck = false\n[sweep]\nseeds = [1]\njobs = 2\n"
    "grid = { \"mixture.x_s\" = [0.02, 0.04] }\n";

}  // namespace

TEST(SweepGrid, AGridOverAnyKeyNamesItsPointsRunsThemAloneResumesAndCombines) {
  granmix::testing::CliDir d;
  d.write("grid.toml", kKeyGrid);
  auto list = d.run("sweep grid.toml --out g --list");
  ASSERT_EQ(list.status, 0) << list.err;
  EXPECT_EQ(list.out,
            "0 g/runs/x_s0.02_seed1 mixture.x_s=0.02 n_b=20 seed=1 status=todo\n"
            "1 g/runs/x_s0.04_seed1 mixture.x_s=0.04 n_b=40 seed=1 status=todo\n");
  EXPECT_FALSE(fs::exists(d.path / "g"));

  // one point alone: its run is the mixture the point gives, its config the keys given
  auto one = d.run("sweep grid.toml --out g --point 1 --quiet");
  ASSERT_EQ(one.status, 0) << one.err;
  const fs::path run1 = d.path / "g/runs/x_s0.04_seed1";
  const auto rows1 = read_rows_csv((run1 / "states.csv").string());
  ASSERT_EQ(rows1.size(), 1u);
  EXPECT_EQ(rows1[0]["N_B_total"].get<double>(), 40.0);
  EXPECT_NEAR(rows1[0]["x_s"].get<double>(), 0.04, 1e-12);
  EXPECT_NEAR(rows1[0]["size_ratio"].get<double>(), std::cbrt(0.04 / 0.96 * 120.0 / 40.0), 1e-9);
  EXPECT_EQ(rows1[0]["size_ratio_given"].get<double>(), 0.5);
  const std::string stored = slurp(run1 / "config.toml");
  EXPECT_NE(stored.find("\nx_s = 0.04\n"), std::string::npos) << stored;
  EXPECT_NE(stored.find("\nsize_ratio = 0.5\n"), std::string::npos) << stored;
  EXPECT_EQ(stored.substr(0, stored.find("[material]")).find("\nn_b = "), std::string::npos) << stored;
  EXPECT_NE(slurp(run1 / "log.txt").find("mixture: n_a = 120, n_b = 40"), std::string::npos);
  EXPECT_FALSE(fs::exists(d.path / "g/runs/x_s0.02_seed1"));

  // combine: the missing point named; the table heads with the point and its key
  auto partial = d.run("sweep grid.toml --out g --combine-only");
  ASSERT_EQ(partial.status, 0) << partial.err;
  EXPECT_NE(partial.err.find("left out of states.csv: --point 0 "), std::string::npos) << partial.err;
  EXPECT_EQ(slurp(d.path / "g/states.csv").rfind("sweep_point,mixture.x_s,N_B_total,", 0), 0u)
      << slurp(d.path / "g/states.csv");

  // the other point dies after its unloading, and the same command finishes it
  ::setenv("GRANMIX_TEST_KILL_AFTER", "unloaded.json", 1);
  auto killed = d.run("sweep grid.toml --out g --quiet");
  ::unsetenv("GRANMIX_TEST_KILL_AFTER");
  EXPECT_NE(killed.status, 0);
  EXPECT_TRUE(fs::exists(d.path / "g/runs/x_s0.02_seed1/checkpoint/unloaded.json"));
  EXPECT_FALSE(fs::exists(d.path / "g/runs/x_s0.02_seed1/states.csv"));
  const auto t1 = fs::last_write_time(run1 / "states.csv");
  auto resumed = d.run("sweep grid.toml --out g --quiet");
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_EQ(fs::last_write_time(run1 / "states.csv"), t1) << "a finished point is not recomputed";
  const auto rows = read_rows_csv((d.path / "g/states.csv").string());
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0]["sweep_point"].get<double>(), 0.0);
  EXPECT_EQ(rows[0]["mixture.x_s"].get<double>(), 0.02);
  EXPECT_EQ(rows[0]["N_B_total"].get<double>(), 20.0);
  EXPECT_EQ(rows[1]["mixture.x_s"].get<double>(), 0.04);
  // the uninterrupted sweep gives the same table
  ASSERT_EQ(d.run("sweep grid.toml --out whole --quiet").status, 0);
  expect_same_results(d.path / "g/states.csv", d.path / "whole/states.csv");
}

TEST(SweepGrid, UnknownAndUnsweepableKeysAreRefusedBeforeAnyRun) {
  granmix::testing::CliDir d;
  for (const auto& [grid, want] : std::vector<std::pair<std::string, std::string>>{
           {"grid = { \"mixture.xs\" = [0.1] }", "sweep.grid: mixture.xs: unknown key"},
           {"grid = { \"sweep.jobs\" = [1, 2] }", "sweep.grid: sweep.jobs cannot be swept"},
           {"points = [{ \"mixture.seed\" = 3 }]", "mixture.seed cannot be swept"}}) {
    d.write("bad.toml", "[sweep]\n" + grid + "\n");
    auto r = d.run("sweep bad.toml --out bad --quiet");
    EXPECT_NE(r.status, 0) << grid;
    EXPECT_NE(r.err.find(want), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(d.path / "bad")) << "nothing written";
  }
}
