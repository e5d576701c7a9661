// Running the granmix binary from a test: exit status, stdout and stderr, in a private
// temporary directory that is removed afterwards.
#pragma once
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "support/temp_dir.hpp"

namespace granmix::testing {

struct CliResult {
  int status = -1;  ///< exit status (-1: killed by a signal)
  std::string out, err;
};

struct CliDir : TestDir {
  std::string write(const std::string& n, const std::string& text) const {
    std::ofstream(file(n)) << text;
    return file(n);
  }
  /// `granmix ARGS` (ARGS as a shell fragment) run in this directory.
  CliResult run(const std::string& args) const {
    const std::string o = file(".stdout"), e = file(".stderr");
    const std::string cmd = "cd '" + path.string() + "' && '" + std::string(GRANMIX_EXE) + "' " + args + " > '" + o +
                            "' 2> '" + e + "' < /dev/null";
    const int w = std::system(cmd.c_str());
    CliResult r;
    r.status = WIFEXITED(w) ? WEXITSTATUS(w) : -1;
    auto slurp = [](const std::string& p) {
      std::ifstream in(p);
      std::stringstream ss;
      ss << in.rdbuf();
      return ss.str();
    };
    r.out = slurp(o);
    r.err = slurp(e);
    std::filesystem::remove(o);
    std::filesystem::remove(e);
    return r;
  }
};

}  // namespace granmix::testing
