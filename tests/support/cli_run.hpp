// What the tests that drive the real `granmix run` share: reading a file whole, one run with
// its output in OUT.log, and a states.csv without the columns that are timings (the only ones
// two identical runs may differ in).
#pragma once
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace granmix::testing {

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Exit status of `[env] granmix run CFG --out OUT --quiet` (GRANMIX_EXE), its output in OUT.log.
inline int run_granmix(const std::filesystem::path& cfg, const std::filesystem::path& out, const std::string& env = "") {
  const std::string cmd = env + " " + GRANMIX_EXE + " run " + cfg.string() + " --out " + out.string() + " --quiet > " +
                          out.string() + ".log 2>&1";
  return std::system(cmd.c_str());
}

/// The text of a CSV table without its columns whose names contain "seconds".
inline std::string csv_without_timings(const std::filesystem::path& csv) {
  std::istringstream in(slurp(csv));
  std::string line, out;
  std::vector<bool> keep;
  for (bool header = true; std::getline(in, line); header = false) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    if (header)
      for (const auto& c : cells) keep.push_back(c.find("seconds") == std::string::npos);
    for (std::size_t k = 0; k < cells.size() && k < keep.size(); ++k)
      if (keep[k]) out += cells[k] + ",";
    out += "\n";
  }
  return out;
}

}  // namespace granmix::testing
