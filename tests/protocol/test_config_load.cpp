// Reading a configuration file: a directory, a device or a huge file is not a configuration,
// and `run` does not check the [sweep] grid it does not use. (Only the API of load_config and
// parse_config, as the code before these checks had it.)
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "support/temp_dir.hpp"
#include "granmix/config.hpp"

namespace fs = std::filesystem;
using namespace granmix;

namespace {

#define EXPECT_HAS(haystack, needle)                                                              \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "'" << (needle) << "' not in: " \
                                                                  << (haystack)

std::string load_error(const std::string& path) {
  try {
    load_config(path);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

fs::path temp_dir(const std::string& name) { return granmix::testing::empty_temp_dir(name); }

}  // namespace

TEST(ConfigLoad, ADirectoryIsNotAConfiguration) {
  // it read as an empty file: the paper's reference case
  const fs::path d = temp_dir("granmix_test_config_dir");
  const std::string e = load_error(d.string());
  EXPECT_HAS(e, d.string());
  EXPECT_HAS(e, "directory");
  fs::remove_all(d);
}

TEST(ConfigLoad, MissingAndNonRegularFilesAreNamed) {
  EXPECT_HAS(load_error("/nonexistent/granmix.toml"), "/nonexistent/granmix.toml: no such file");
  // a device reads as empty too
  EXPECT_HAS(load_error("/dev/null"), "/dev/null is not a regular file");
  const fs::path d = temp_dir("granmix_test_config_big");
  const fs::path big = d / "big.toml";
  {
    std::ofstream o(big);
    const std::string line(1023, '#');
    for (int i = 0; i < 17 * 1024; ++i) o << line << '\n';
  }
  EXPECT_HAS(load_error(big.string()), "too large");
  fs::remove_all(d);
}

TEST(ConfigLoad, ARegularFileLoadsAndErrorsNameIt) {
  const fs::path d = temp_dir("granmix_test_config_file");
  const fs::path f = d / "c.toml";
  std::ofstream(f) << "[mixture]\nn_a = 120\nn_b = 6\n";
  EXPECT_EQ(load_config(f.string()).mixture.n_a, 120);
  std::ofstream(f) << "[mixture]\nn_a = 120\nn_b = 1\n";
  EXPECT_HAS(load_error(f.string()), "config: " + f.string() + ": mixture.n_b = 1");
  fs::remove_all(d);
}

TEST(ConfigLoad, RunDoesNotCheckTheSweepGrid) {
  // the default sweep.n_b = [50, ...] gives r_B/r_A > 1 at n_a = 2000: `run` refused the mixture
  const RunConfig c = parse_config("[mixture]\nn_a = 2000\nn_b = 200\n");
  EXPECT_EQ(c.mixture.n_a, 2000);
}

