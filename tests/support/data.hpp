// Small data files shipped with the tests (tests/data/, README.md there says where each comes
// from), so that a clone runs every test without the project's ../shared folder.
#pragma once
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace granmix::testing {

inline std::filesystem::path data_dir() {
#ifdef GRANMIX_SOURCE_DIR
  return std::filesystem::path(GRANMIX_SOURCE_DIR) / "tests" / "data";
#else
  return std::filesystem::path(__FILE__).parent_path().parent_path() / "data";
#endif
}

/// tests/data/<name>; throws if it is missing (a broken checkout is a failure, not a skip).
inline std::string data_file(const std::string& name) {
  const auto p = data_dir() / name;
  if (!std::filesystem::exists(p)) throw std::runtime_error("test data file missing: " + p.string());
  return p.string();
}

/// Gunzips tests/data/<name>.gz to `out` (with gzip(1)); throws on failure.
inline void gunzip_data(const std::string& name, const std::string& out) {
  const std::string gz = data_file(name + ".gz");
  if (std::system(("gzip -dc '" + gz + "' > '" + out + "'").c_str()) != 0)
    throw std::runtime_error("cannot gunzip " + gz + " to " + out);
}

}  // namespace granmix::testing
