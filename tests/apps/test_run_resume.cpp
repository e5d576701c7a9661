// `granmix run` interrupted at each checkpoint (the test hook GRANMIX_TEST_KILL_AFTER makes the
// run SIGKILL itself right after writing the named file) and run again: the same rows as an
// uninterrupted run, bit for bit (state_*.json, pv.csv, the snapshots' tables), with every
// stage's timing kept, and the resumed run saying what it reuses. An interruption (SIGINT,
// SIGTERM) says what the directory keeps. Every run writes log.txt with timestamped stage lines,
// also on stderr when that is not a terminal. Also the CLI's path checks: --out not UTF-8.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <ctime>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "support/cli_run.hpp"
#include "granmix/run.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

using granmix::testing::run_granmix;
using granmix::testing::slurp;

namespace {

const char* kConfig =
    "[mixture]\nn_a = 120\nn_b = 6\n[protocol]\nnu_states = [0.72, 0.80]\nremove_fines_state = false\n"
    "bulk_modulus_crosscheck = false\n";

/// A directory of this process under the system's temporary directory (tests of other builds
/// may run at the same time).
fs::path private_temp_dir(const std::string& name) {
  return fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
}

json without_timings(json row) {
  for (auto it = row.begin(); it != row.end();)
    if (it.key().find("seconds") != std::string::npos) it = row.erase(it);
    else ++it;
  return row;
}

/// states.csv without its *_seconds columns.
std::string table_without_timings(const fs::path& csv) {
  auto rows = granmix::read_rows_csv(csv.string());
  std::string s;
  for (auto& r : rows) s += without_timings(r).dump() + "\n";
  return s;
}

}  // namespace

TEST(RunResume, FromEveryCheckpointGivesTheRowsOfAnUninterruptedRun) {
  const fs::path base = private_temp_dir("granmix_test_run_resume");
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path cfg = base / "run.toml";
  std::ofstream(cfg) << kConfig;
  const fs::path ref = base / "ref";
  ASSERT_EQ(run_granmix(cfg, ref), 0) << slurp(ref.string() + ".log");
  const std::map<std::string, std::string> resumed_from{
      {"prepared.h5", "checkpoint/prepared.h5"},         {"unload_nu0.8000.h5", "checkpoint/prepared.h5"},
      {"unloaded.json", "checkpoint/unloaded.json"},     {"state_nu0.8000.json", "1 of 2 states finished"},
      {"state_nu0.7200.json", "2 of 2 states finished"}, {"states.csv", "2 of 2 states finished"}};
  for (const std::string at : {"prepared.h5", "unload_nu0.8000.h5", "unloaded.json", "state_nu0.8000.json",
                               "state_nu0.7200.json", "states.csv"}) {
    const fs::path out = base / ("after_" + at);
    const int rc = run_granmix(cfg, out, "GRANMIX_TEST_KILL_AFTER=" + at);
    ASSERT_NE(rc, 0) << at << ": the hook did not stop the run";
    ASSERT_TRUE(fs::exists(out / at) || fs::exists(out / "checkpoint" / at)) << at;
    EXPECT_FALSE(fs::exists(out / "run.json")) << at;
    ASSERT_EQ(run_granmix(cfg, out), 0) << at << ": " << slurp(out.string() + ".log");
    // the resumed run says what it reuses (also with --quiet)
    const std::string said = slurp(out.string() + ".log");
    EXPECT_NE(said.find("resuming " + out.string() + " from "), std::string::npos) << at << ": " << said;
    EXPECT_NE(said.find(resumed_from.at(at)), std::string::npos) << at << ": " << said;
    for (const char* f : {"state_nu0.8000.json", "state_nu0.7200.json"})
      EXPECT_EQ(without_timings(json::parse(slurp(out / f))), without_timings(json::parse(slurp(ref / f))))
          << "after " << at << ": " << f;
    EXPECT_EQ(table_without_timings(out / "states.csv"), table_without_timings(ref / "states.csv")) << at;
    EXPECT_EQ(slurp(out / "pv.csv"), slurp(ref / "pv.csv")) << "after " << at << ": every p-V row kept";
    const json info = json::parse(slurp(out / "run.json"));
    for (const char* stage : {"prepare_s", "load_unload_s", "state_nu0.8000_s", "state_nu0.7200_s"}) {
      EXPECT_TRUE(info["timings_s"].contains(stage)) << "after " << at << ": " << stage;
      EXPECT_TRUE(info["cpu_timings_s"].contains(stage)) << "after " << at << ": " << stage;
    }
    EXPECT_GE(info["cpu_s"].get<double>(), info["cpu_timings_s"]["load_unload_s"].get<double>()) << at;
  }
  fs::remove_all(base);
}

TEST(RunCli, OutPathsThatAreNotUtf8AreRefusedBeforeAnyWork) {
  const fs::path base = private_temp_dir("granmix_test_run_utf8");
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path cfg = base / "run.toml";
  std::ofstream(cfg) << kConfig;
  const fs::path out = base / "bad\xff\xfe";
  const int rc = run_granmix(cfg, out);
  EXPECT_NE(rc, 0);
  EXPECT_NE(slurp(out.string() + ".log").find("not valid UTF-8"), std::string::npos) << slurp(out.string() + ".log");
  EXPECT_FALSE(fs::exists(out)) << "refused before the run started";
  fs::remove_all(base);
}

namespace {

/// The lines of `text`.
std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> v;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) v.push_back(l);
  return v;
}

/// Seconds since the epoch of a log line's stamp "2026-12-16T08:50:00Z" (-1: no stamp).
long long stamp_seconds(const std::string& line) {
  static const std::regex re(R"(^(\d{4})-(\d\d)-(\d\d)T(\d\d):(\d\d):(\d\d)Z )");
  std::smatch m;
  if (!std::regex_search(line, m, re)) return -1;
  std::tm tm{};
  tm.tm_year = std::stoi(m[1]) - 1900;
  tm.tm_mon = std::stoi(m[2]) - 1;
  tm.tm_mday = std::stoi(m[3]);
  tm.tm_hour = std::stoi(m[4]);
  tm.tm_min = std::stoi(m[5]);
  tm.tm_sec = std::stoi(m[6]);
  return (long long)timegm(&tm);
}

/// `[env] granmix run CFG --out OUT [extra]`, stdout to OUT.out and stderr to OUT.err (files:
/// not a terminal); returns the exit status as std::system gives it.
int run_split(const fs::path& cfg, const fs::path& out, const std::string& extra, const std::string& env = "") {
  const std::string cmd = env + " " + GRANMIX_EXE + " run " + cfg.string() + " --out " + out.string() + " " + extra +
                          " > " + out.string() + ".out 2> " + out.string() + ".err < /dev/null";
  return std::system(cmd.c_str());
}

struct Base {
  fs::path dir, cfg;
  explicit Base(const std::string& name) : dir(private_temp_dir(name)) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    cfg = dir / "run.toml";
    std::ofstream(cfg) << kConfig;
  }
  ~Base() { fs::remove_all(dir); }
};

}  // namespace

TEST(RunLog, EveryRunWritesTimestampedStageLinesAlsoOnStderrOffATerminal) {
  const Base b("granmix_test_run_log");
  const fs::path out = b.dir / "run";
  const long long t0 = (long long)std::time(nullptr);
  ASSERT_EQ(run_split(b.cfg, out, ""), 0) << slurp(out.string() + ".err");
  const long long t1 = (long long)std::time(nullptr);
  const std::string log = slurp(out / "log.txt");
  const auto lines = lines_of(log);
  ASSERT_GE(lines.size(), 8u) << log;
  long long prev = 0;
  for (const auto& l : lines) {
    const long long t = stamp_seconds(l);
    ASSERT_GE(t, 0) << "a line without a UTC time stamp: " << l;
    EXPECT_GE(t, t0 - 1) << l;
    EXPECT_LE(t, t1 + 1) << l;
    EXPECT_GE(t, prev) << "time stamps out of order: " << l;
    prev = t;
  }
  // what a person follows: the start, every dynamic stage with nu and pressure, the ETA, each
  // state, the end
  for (const std::string& s : std::vector<std::string>{"starting " + out.string() + ": 126 particles, 2 states", "[n_b=6] stage=randomize start nu=0.3000 ",
        "stage=prepare start", "stage=relax nu_0 start", "stage=load start nu=0.6400 ", "stage=unload start",
        " Pa p_n=", "run ETA ", "+ 2 states", "state nu0.8000 start (1 of 2 this session: relax and measure); run ETA ",
        "state nu0.8000 finished (1 of 2 this session); run ETA ", "state nu0.7200 start (2 of 2 ",
        "state nu0.7200 finished (2 of 2 this session)", "[n_b=6] finished: 2 states in states.csv, run.json"})
    EXPECT_NE(log.find(s), std::string::npos) << "log.txt lacks '" << s << "':\n" << log;
  EXPECT_NE(lines.front().find("starting"), std::string::npos) << "the first line: " << lines.front();
  EXPECT_NE(lines.back().find("finished: 2 states"), std::string::npos) << lines.back();
  // stderr is a file here: the same lines, in the same order (and nothing else but warnings)
  const std::string err = slurp(out.string() + ".err");
  std::size_t at = 0;
  for (const auto& l : lines) {
    const auto f = err.find(l, at);
    EXPECT_NE(f, std::string::npos) << "not on stderr: " << l << "\nstderr:\n" << err;
    if (f != std::string::npos) at = f + l.size();
  }
  EXPECT_EQ(err.find('\r'), std::string::npos) << "terminal control characters off a terminal";
  EXPECT_NE(slurp(out.string() + ".out").find("N_B_total"), std::string::npos) << "the table on stdout";

  // --quiet: log.txt as before, stderr without the stage lines
  const fs::path quiet = b.dir / "quiet";
  ASSERT_EQ(run_split(b.cfg, quiet, "--quiet"), 0) << slurp(quiet.string() + ".err");
  EXPECT_NE(slurp(quiet / "log.txt").find("stage=load start"), std::string::npos);
  EXPECT_EQ(slurp(quiet.string() + ".err").find("stage="), std::string::npos) << slurp(quiet.string() + ".err");

  // a second session appends: the finished run is reported as such, in the same log
  ASSERT_EQ(run_split(b.cfg, out, "--quiet"), 0);
  const std::string again = slurp(out / "log.txt");
  EXPECT_EQ(again.substr(0, log.size()), log);
  EXPECT_NE(again.find("holds the finished run of this configuration", log.size()), std::string::npos) << again;
}

TEST(RunLog, AStartThatFailsLeavesNoLogBehind) {
  const Base b("granmix_test_run_log_fail");
  // a configuration another run holds: refused, and no log.txt is added to that directory
  const fs::path out = b.dir / "run";
  fs::create_directories(out / "checkpoint");
  std::ofstream(out / "config.toml") << "[mixture]\nn_a = 121\n";
  std::ofstream(out / "checkpoint" / "unloaded.json") << "{}";
  ASSERT_NE(run_split(b.cfg, out, ""), 0);
  const std::string err = slurp(out.string() + ".err");
  EXPECT_NE(err.find("granmix: error: "), std::string::npos) << err;
  EXPECT_NE(err.find("mixture.n_a: 121 -> 120"), std::string::npos) << "the differing key is named: " << err;
  EXPECT_FALSE(fs::exists(out / "log.txt"));
}

TEST(RunResume, AnInterruptionSaysWhatTheDirectoryKeeps) {
  const Base b("granmix_test_run_interrupt");
  struct Case {
    std::string after, signal, kept;
  };
  for (const Case& c : {Case{"prepared.h5", "INT", "the prepared state (checkpoint/prepared.h5)"},
                        Case{"unloaded.json", "INT", "the unloading and its captured states (checkpoint/unloaded.json)"},
                        Case{"state_nu0.8000.json", "TERM", "1 of 2 states (state_nu*.json)"}}) {
    const fs::path out = b.dir / ("after_" + c.after);
    const int st = run_split(b.cfg, out, "--quiet",
                             "GRANMIX_TEST_KILL_AFTER=" + c.after + " GRANMIX_TEST_KILL_SIGNAL=" + c.signal);
    // ended by the signal, as without the message (the shell reports 128 + signal number)
    EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 128 + (c.signal == "INT" ? SIGINT : SIGTERM)) << c.after << " " << st;
    const std::string want = "granmix: interrupted: kept in " + out.string() + ": ";
    const std::string err = slurp(out.string() + ".err");
    EXPECT_NE(err.find(want), std::string::npos) << c.after << ": " << err;
    EXPECT_NE(err.find(c.kept), std::string::npos) << c.after << ": " << err;
    EXPECT_NE(err.find("run the same command again to resume"), std::string::npos) << err;
    const auto lines = lines_of(slurp(out / "log.txt"));
    ASSERT_FALSE(lines.empty());
    EXPECT_GE(stamp_seconds(lines.back()), 0) << lines.back();
    EXPECT_NE(lines.back().find(want), std::string::npos) << "the last line of log.txt: " << lines.back();
    EXPECT_NE(lines.back().find(c.kept), std::string::npos) << lines.back();
    // and the run resumes from there
    ASSERT_EQ(run_split(b.cfg, out, "--quiet"), 0) << slurp(out.string() + ".err");
    EXPECT_NE(slurp(out.string() + ".err").find("resuming " + out.string()), std::string::npos);
  }
}
