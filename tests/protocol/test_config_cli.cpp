// The configuration errors of `granmix run` and `granmix sweep` through the real binary: a
// non-zero exit, a message naming the problem, and no output directory started. Each command
// runs under `timeout`: the code before these checks started the paper's run instead.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "support/temp_dir.hpp"
#include "granmix/config.hpp"

namespace fs = std::filesystem;

namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAsan = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAsan = true;
#else
constexpr bool kAsan = false;
#endif
#else
constexpr bool kAsan = false;
#endif

struct Result {
  int rc;
  std::string output;
};

Result run_granmix(const std::string& args, const fs::path& dir, const std::string& limits = "") {
  const fs::path log = dir / "out.log";
  const std::string cmd = limits + "timeout 20 " + std::string(GRANMIX_EXE) + " " + args + " > '" + log.string() +
                          "' 2>&1";
  const int st = std::system(("sh -c \"" + cmd + "\"").c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, ss.str()};
}

fs::path temp_dir(const std::string& name) { return granmix::testing::empty_temp_dir(name); }

}  // namespace

TEST(ConfigCli, RunRefusesADirectoryAsItsConfiguration) {
  const fs::path d = temp_dir("granmix_test_cli_dir");
  fs::create_directories(d / "cfg");
  const Result r = run_granmix("run '" + (d / "cfg").string() + "' --out '" + (d / "out").string() + "' --quiet", d);
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find((d / "cfg").string() + " is a directory"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "out"));
  fs::remove_all(d);
}

TEST(ConfigCli, SweepRefusesAConfigurationWithoutASweepSection) {
  const fs::path d = temp_dir("granmix_test_cli_nosweep");
  std::ofstream(d / "c.toml") << "[mixture]\nn_a = 120\n[protocol]\nnu_states = [0.8]\n";
  const Result r = run_granmix("sweep '" + (d / "c.toml").string() + "' --out '" + (d / "out").string() + "' --quiet", d);
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find("[sweep]: missing"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "out" / "runs"));
  fs::remove_all(d);
}

TEST(ConfigCli, ARunTooLargeForTheMachineIsRefusedBeforeAllocating) {
  // n_a = 1e8 ended in a bare std::bad_alloc (under a 4 GB address-space limit, which the
  // sanitizers' shadow memory cannot live with; the check itself needs no limit)
  const fs::path d = temp_dir("granmix_test_cli_memory");
  std::ofstream(d / "c.toml") << "[mixture]\nn_a = 100000000\nn_b = 5000000\n";
  const Result r = run_granmix("run '" + (d / "c.toml").string() + "' --out '" + (d / "out").string() + "' --quiet", d,
                           kAsan ? "" : "ulimit -v 4000000; ");
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find("105000000 particles need about "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("GB of memory"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("bad_alloc"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "out"));
  fs::remove_all(d);
}

TEST(ConfigCli, ErrorsNameTheFileKeyAndValue) {
  const fs::path d = temp_dir("granmix_test_cli_value");
  std::ofstream(d / "c.toml") << "[mixture]\nn_a = 4294967396\n";
  const Result r = run_granmix("run '" + (d / "c.toml").string() + "' --out '" + (d / "out").string() + "' --quiet", d);
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find((d / "c.toml").string() + ":2: mixture.n_a = 4294967396"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "out"));
  fs::remove_all(d);
}

TEST(ConfigCli, ListShowsEveryKeyWithItsDefaultAndRange) {
  const fs::path d = temp_dir("granmix_test_cli_list");
  const Result r = run_granmix("config --list", d);
  ASSERT_EQ(r.rc, 0) << r.output;
  const granmix::RunConfig defaults;
  for (const auto& k : granmix::config_keys()) {
    const std::string line_start = "\n" + k.full_name() + " ";
    const auto at = r.output.find(line_start);
    ASSERT_NE(at, std::string::npos) << k.full_name() << " not listed:\n" << r.output;
    const std::string line = r.output.substr(at + 1, r.output.find('\n', at + 1) - at - 1);
    EXPECT_NE(line.find(" " + k.value_text(defaults) + " "), std::string::npos) << line;
    EXPECT_NE(line.find(" " + k.range_text() + " "), std::string::npos) << line;
    EXPECT_NE(line.find(k.meaning), std::string::npos) << line;
  }
  const Result md = run_granmix("config --list --markdown", d);
  ASSERT_EQ(md.rc, 0) << md.output;
  EXPECT_NE(md.output.find("| `protocol.relax_force_tol` | number | `1e-06` | (0, 0.1] |  | relaxed when max \\|F_i\\|"),
            std::string::npos)
      << md.output;
  // a file: checked as `run` checks it, written in full
  std::ofstream(d / "c.toml") << "[mixture]\nn_a = 2000\nn_b = 200\n";
  const Result f = run_granmix("config '" + (d / "c.toml").string() + "'", d);
  EXPECT_EQ(f.rc, 0) << f.output;
  EXPECT_NE(f.output.find("[mixture]\nn_a = 2000\nn_b = 200\nphi = 0.05\n"), std::string::npos) << f.output;
  const Result s = run_granmix("config '" + (d / "c.toml").string() + "' --sweep", d);
  EXPECT_EQ(s.rc, 1) << s.output;
  EXPECT_NE(s.output.find("[sweep]: missing"), std::string::npos) << s.output;
  fs::remove_all(d);
}
