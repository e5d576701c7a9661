// The committed fuzz corpora (fuzz/corpus/<target>/, docs/fuzzing.md) as regression tests: every
// seed reads, and every input a fuzzer found (regress-*) is refused with std::runtime_error,
// never a crash, a hang or another exception. Each read runs in a forked child with a time
// limit so that a regression shows as the input that failed.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "granmix/snapshot_hdf5.hpp"
#include "granmix/lammps_data.hpp"
#include "granmix/snapshot.hpp"

using namespace granmix;
namespace fs = std::filesystem;

namespace {

// 0: refused (std::runtime_error), 1: read, 2: other exception, 100 + signal.
int in_child(const std::function<void()>& read) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::alarm(20);  // a hang becomes SIGALRM
    int rc = 1;
    try {
      read();
    } catch (const std::runtime_error&) {
      rc = 0;
    } catch (...) {
      rc = 2;
    }
    ::_exit(rc);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 100 + WTERMSIG(status);
}

std::vector<fs::path> corpus(const std::string& target) {
  std::vector<fs::path> v;
  const fs::path dir = fs::path(GRANMIX_SOURCE_DIR) / "fuzz" / "corpus" / target;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

void check(const std::string& target, const std::function<void(const std::string&)>& read) {
  const auto files = corpus(target);
  ASSERT_FALSE(files.empty()) << "no corpus for " << target;
  int regressions = 0;
  for (const auto& f : files) {
    const bool regress = f.filename().string().rfind("regress-", 0) == 0;
    regressions += regress;
    const int r = in_child([&] { read(f.string()); });
    EXPECT_EQ(r, regress ? 0 : 1) << f << (regress ? " must be refused" : " must read") << " (outcome " << r << ")";
  }
  EXPECT_GT(regressions, 0);
}

}  // namespace

TEST(FuzzCorpus, Snapshot) { check("fuzz_snapshot", [](const std::string& p) { read_snapshot(p); }); }
TEST(FuzzCorpus, LammpsData) { check("fuzz_lammps_data", [](const std::string& p) { read_lammps_data(p); }); }
