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

Result granmix(const std::string& args, const fs::path& dir, const std::string& limits = "") {
  const fs::path log = dir / "out.log";
  const std::string cmd = limits + "timeout 20 " + std::string(GRANMIX_EXE) + " " + args + " > '" + log.string() +
                          "' 2>&1";
  const int st = std::system(("sh -c \"" + cmd + "\"").c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, ss.str()};
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(ConfigCli, RunRefusesADirectoryAsItsConfiguration) {
  const fs::path d = temp_dir("granmix_test_cli_dir");
  fs::create_directories(d / "cfg");
  const Result r = granmix("run '" + (d / "cfg").string() + "' --out '" + (d / "out").string() + "' --quiet", d);
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find((d / "cfg").string() + " is a directory"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "out"));
  fs::remove_all(d);
}

TEST(ConfigCli, SweepRefusesAConfigurationWithoutASweepSection) {
  const fs::path d = temp_dir("granmix_test_cli_nosweep");
  std::ofstream(d / "c.toml") << "[mixture]\nn_a = 120\n[protocol]\nnu_states = [0.8]\n";
  const Result r = granmix("sweep '" + (d / "c.toml").string() + "' --out '" + (d / "out").string() + "' --quiet", d);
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
  const Result r = granmix("run '" + (d / "c.toml").string() + "' --out '" + (d / "out").string() + "' --quiet", d,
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
  const Result r = granmix("run '" + (d / "c.toml").string() + "' --out '" + (d / "out").string() + "' --quiet", d);
  EXPECT_EQ(r.rc, 1) << r.output;
  EXPECT_NE(r.output.find((d / "c.toml").string() + ":2: mixture.n_a = 4294967396"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "out"));
  fs::remove_all(d);
}
