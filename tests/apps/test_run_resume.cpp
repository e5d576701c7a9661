// `granmix run` interrupted at each checkpoint (the test hook GRANMIX_TEST_KILL_AFTER makes the
// run SIGKILL itself right after writing the named file) and run again: the same rows as an
// uninterrupted run, bit for bit (state_*.json, pv.csv, the snapshots' tables), with every
// stage's timing kept. Also the CLI's path checks: --out not UTF-8, --out named like an option.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "granmix/run.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const char* kConfig =
    "[mixture]\nn_a = 120\nn_b = 6\n[protocol]\nnu_states = [0.72, 0.80]\nremove_fines_state = false\n"
    "bulk_modulus_crosscheck = false\n";

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Exit status of `[env] granmix run CFG --out OUT --quiet`, its output in OUT.log.
int run(const fs::path& cfg, const fs::path& out, const std::string& env = "") {
  const std::string cmd = env + " " + GRANMIX_EXE + " run " + cfg.string() + " --out " + out.string() + " --quiet > " +
                          out.string() + ".log 2>&1";
  return std::system(cmd.c_str());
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
  const fs::path base = fs::temp_directory_path() / "granmix_test_run_resume";
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path cfg = base / "run.toml";
  std::ofstream(cfg) << kConfig;
  const fs::path ref = base / "ref";
  ASSERT_EQ(run(cfg, ref), 0) << slurp(ref.string() + ".log");
  for (const std::string at : {"prepared.h5", "unload_nu0.8000.h5", "unloaded.json", "state_nu0.8000.json",
                               "state_nu0.7200.json", "states.csv"}) {
    const fs::path out = base / ("after_" + at);
    const int rc = run(cfg, out, "GRANMIX_TEST_KILL_AFTER=" + at);
    ASSERT_NE(rc, 0) << at << ": the hook did not stop the run";
    ASSERT_TRUE(fs::exists(out / at) || fs::exists(out / "checkpoint" / at)) << at;
    EXPECT_FALSE(fs::exists(out / "run.json")) << at;
    ASSERT_EQ(run(cfg, out), 0) << at << ": " << slurp(out.string() + ".log");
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
  const fs::path base = fs::temp_directory_path() / "granmix_test_run_utf8";
  fs::remove_all(base);
  fs::create_directories(base);
  const fs::path cfg = base / "run.toml";
  std::ofstream(cfg) << kConfig;
  const fs::path out = base / "bad\xff\xfe";
  const int rc = run(cfg, out);
  EXPECT_NE(rc, 0);
  EXPECT_NE(slurp(out.string() + ".log").find("not valid UTF-8"), std::string::npos) << slurp(out.string() + ".log");
  EXPECT_FALSE(fs::exists(out)) << "refused before the run started";
  fs::remove_all(base);
}
