// Writes that fail must be noticed, and temporaries must be safe: a file-size limit
// (RLIMIT_FSIZE with SIGXFSZ ignored, so write() fails with EFBIG) makes write_snapshot,
// write_file_atomically and the CLI fail cleanly with nothing under the final name; a
// symbolic link at the target or at a guessable temporary name is never written through;
// temporaries of concurrent writers never collide.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "support/temp_dir.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/lammps_data.hpp"
#include "granmix/atomic_file.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/xdmf.hpp"

using namespace granmix;
namespace fs = std::filesystem;

namespace {

using TempDir = granmix::testing::TestDir;

std::string slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Snapshot packing(std::size_t n) {
  Snapshot s;
  s.box = Box({1e-2, 1e-2, 1e-2});
  for (std::size_t i = 0; i < n; ++i) {
    const double t = double(i) / double(n);
    s.position.push_back({t * 1e-2, (0.5 * t) * 1e-2, (1 - t) * 0.9e-2});
    s.radius.push_back(i % 3 ? 5e-4 : 1e-3);
    s.species.push_back(i % 3 ? 1 : 0);
    s.velocity.push_back({t, -t, 2 * t});
  }
  s.stage = "test";
  return s;
}

// Runs `body` in a child with the file-size limit `bytes` and SIGXFSZ ignored. Returns
// 0 if body threw std::runtime_error, 1 if it returned, 2 for another exception, 100 + the
// signal if the child was killed.
int limited(rlim_t bytes, const std::function<void()>& body) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit lim{bytes, bytes};
    if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) ::_exit(3);
    int rc = 1;
    try {
      body();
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

}  // namespace

// The snapshot (1000 particles, ~60 KB) does not fit under a 10 KB limit: before, the failed
// H5Fclose went unnoticed, the truncated temporary was renamed into place (and the process
// crashed at exit); now write_snapshot throws and leaves nothing.
TEST(AtomicWrite, SnapshotOverTheFileSizeLimitFailsAndLeavesNothing) {
  TempDir d;
  const std::string p = d.file("big.h5");
  EXPECT_EQ(limited(10 * 1024, [&] { write_snapshot(p, packing(1000)); }), 0) << "write_snapshot did not throw";
  EXPECT_TRUE(d.names().empty()) << "left behind: " << d.names().front();
  // an existing good file is kept as it was
  write_snapshot(p, packing(10));
  const std::string before = slurp(p);
  EXPECT_EQ(limited(10 * 1024, [&] { write_snapshot(p, packing(1000)); }), 0);
  EXPECT_EQ(slurp(p), before);
  EXPECT_EQ(d.names().size(), 1u);
  EXPECT_EQ(read_snapshot(p).size(), 10u);
}

TEST(AtomicWrite, TextOverTheFileSizeLimitFailsAndLeavesNothing) {
  TempDir d;
  const std::string big(50000, 'x');
  EXPECT_EQ(limited(10 * 1024, [&] { write_file_atomically(d.file("a.txt"), big); }), 0);
  EXPECT_EQ(limited(10 * 1024, [&] { write_lammps_data(d.file("a.data"), packing(1000)); }), 0);
  EXPECT_EQ(limited(1024, [&] { write_xdmf(d.file("a.h5"), packing(1000)); }), 0);
  EXPECT_TRUE(d.names().empty()) << "left behind: " << d.names().front();
}

TEST(AtomicWrite, TheErrorNamesTheFileAndTheReason) {
  TempDir d;
  const std::string p = d.file("named.h5");
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit lim{4096, 4096};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    try {
      write_snapshot(p, packing(1000));
    } catch (const std::runtime_error& e) {
      const std::string m = e.what();
      ::_exit(m.find(p) != std::string::npos && m.find("File too large") != std::string::npos ? 0 : 4);
    }
    ::_exit(1);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

// `granmix run` under the limit of the reproduction: a clean error (no crash), exit
// != 0, no truncated file under a final name; the same command without the limit resumes
// and finishes.
TEST(AtomicWrite, RunUnderAFileSizeLimitFailsCleanlyAndResumes) {
  ASSERT_TRUE(fs::exists(GRANMIX_EXE)) << "granmix not built at " << GRANMIX_EXE;
  TempDir d;
  const std::string cfg = d.file("tiny.toml");
  std::ofstream(cfg) << "[mixture]\nn_a = 100\nn_b = 40\n[protocol]\nnu_states = [0.72, 0.80]\n";
  const std::string out = d.file("F");
  for (const rlim_t limit : {rlim_t(10 * 1024), rlim_t(30 * 1024)}) {
    SCOPED_TRACE("limit " + std::to_string(limit));
    fs::remove_all(out);
    const pid_t pid = ::fork();
    if (pid == 0) {
      std::signal(SIGXFSZ, SIG_IGN);
      const rlimit lim{limit, limit};
      ::setrlimit(RLIMIT_FSIZE, &lim);
      const std::string err = d.file("err.txt");
      std::freopen(err.c_str(), "w", stderr);
      std::freopen("/dev/null", "w", stdout);
      ::execl(GRANMIX_EXE, GRANMIX_EXE, "run", cfg.c_str(), "--out", out.c_str(), "--quiet", (char*)nullptr);
      ::_exit(127);
    }
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
    EXPECT_NE(WEXITSTATUS(status), 0);
    const std::string err = slurp(d.file("err.txt"));
    EXPECT_NE(err.find("File too large"), std::string::npos) << err;
    // a run that fails before its first result is kept removes what it started (nothing to
    // resume); otherwise every file left must be whole
    if (fs::exists(out)) {
      for (const auto& e : fs::recursive_directory_iterator(out)) {
        const std::string name = e.path().filename().string();
        EXPECT_EQ(name.find(".tmp"), std::string::npos) << "temporary left behind: " << e.path();
        if (e.path().extension() == ".h5") EXPECT_NO_THROW(read_snapshot(e.path().string())) << e.path();
      }
    }
    const int rc = std::system((std::string(GRANMIX_EXE) + " run '" + cfg + "' --out '" + out + "' --quiet > /dev/null 2>&1").c_str());
    EXPECT_EQ(rc, 0) << "the rerun without the limit did not resume";
    EXPECT_TRUE(fs::exists(fs::path(out) / "state_nu0.8000.h5"));
    EXPECT_TRUE(fs::exists(fs::path(out) / "states.csv"));
  }
}

// A symbolic link planted at the old fixed temporary name OUT.tmp (or at OUT.tmp.<pid>) is
// never followed: the file it points to is untouched.
TEST(AtomicWrite, APlantedLinkAtAGuessableTemporaryIsNotFollowed) {
  TempDir d;
  const std::string victim = d.file("victim.txt");
  std::ofstream(victim) << "precious\n";
  const std::string out = d.file("out.data");
  fs::create_symlink(victim, out + ".tmp");
  fs::create_symlink(victim, out + ".tmp." + std::to_string(::getpid()));
  write_lammps_data(out, packing(5));
  write_snapshot(d.file("s.h5"), packing(5));
  fs::create_symlink(victim, d.file("s.h5.tmp." + std::to_string(::getpid())));
  write_snapshot(d.file("s.h5"), packing(5));
  write_file_atomically(d.file("t.txt"), "x");
  EXPECT_EQ(slurp(victim), "precious\n");
  EXPECT_TRUE(fs::is_symlink(out + ".tmp"));
  EXPECT_EQ(read_lammps_data(out).size(), 5u);
}

TEST(AtomicWrite, CliExportThroughAPlantedLinkAtOutTmp) {
  ASSERT_TRUE(fs::exists(GRANMIX_EXE)) << "granmix not built at " << GRANMIX_EXE;
  TempDir d;
  const std::string victim = d.file("victim.txt");
  std::ofstream(victim) << "precious\n";
  write_snapshot(d.file("s.h5"), packing(5));
  fs::create_symlink(victim, d.file("out.data.tmp"));
  const int rc = std::system((std::string(GRANMIX_EXE) + " export-lammps '" + d.file("s.h5") + "' --out '" +
                              d.file("out.data") + "' > /dev/null 2>&1").c_str());
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(slurp(victim), "precious\n");
  EXPECT_EQ(read_lammps_data(d.file("out.data")).size(), 5u);
}

// The target itself being a symbolic link is refused with an error naming it; the link and
// its target are left as they were.
TEST(AtomicWrite, ASymlinkTargetIsRefused) {
  TempDir d;
  const std::string victim = d.file("victim.txt");
  std::ofstream(victim) << "precious\n";
  const std::string link = d.file("link.out");
  fs::create_symlink(victim, link);
  auto message = [](const std::function<void()>& f) {
    try {
      f();
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  for (const std::string& m : {message([&] { write_file_atomically(link, "x"); }),
                               message([&] { write_snapshot(link, packing(3)); }),
                               message([&] { write_lammps_data(link, packing(3)); })}) {
    EXPECT_NE(m.find(link), std::string::npos) << m;
    EXPECT_NE(m.find("symbolic link"), std::string::npos) << m;
  }
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(slurp(victim), "precious\n");
  EXPECT_EQ(d.names().size(), 2u) << "a temporary was left behind";
}

TEST(AtomicWrite, CliExportRefusesASymlinkTarget) {
  ASSERT_TRUE(fs::exists(GRANMIX_EXE)) << "granmix not built at " << GRANMIX_EXE;
  TempDir d;
  const std::string victim = d.file("victim.txt");
  std::ofstream(victim) << "precious\n";
  write_snapshot(d.file("s.h5"), packing(5));
  fs::create_symlink(victim, d.file("out.data"));
  const int rc = std::system((std::string(GRANMIX_EXE) + " export-lammps '" + d.file("s.h5") + "' --out '" +
                              d.file("out.data") + "' > /dev/null 2> '" + d.file("err.txt") + "'").c_str());
  EXPECT_NE(rc, 0);
  EXPECT_NE(slurp(d.file("err.txt")).find("symbolic link"), std::string::npos) << slurp(d.file("err.txt"));
  EXPECT_TRUE(fs::is_symlink(d.file("out.data")));
  EXPECT_EQ(slurp(victim), "precious\n");
}

// Many writers of one target at once (here: open AtomicFiles in one process, and children of
// a fork writing concurrently) get distinct temporaries; every final file is whole.
TEST(AtomicWrite, TemporariesNeverCollide) {
  TempDir d;
  const std::string target = d.file("same.txt");
  {
    std::vector<std::unique_ptr<AtomicFile>> open;
    std::set<std::string> temps;
    for (int i = 0; i < 200; ++i) {
      open.push_back(std::make_unique<AtomicFile>(target));
      temps.insert(open.back()->temp_path());
    }
    EXPECT_EQ(temps.size(), 200u);
    for (const auto& t : temps) {
      EXPECT_EQ(t.rfind(target + ".tmp.", 0), 0u) << t;  // in the target's directory
      EXPECT_NE(t, target + ".tmp." + std::to_string(::getpid())) << "guessable name";
    }
  }
  EXPECT_TRUE(d.names().empty()) << "uncommitted temporaries must be removed";
  std::vector<pid_t> kids;
  for (int k = 0; k < 8; ++k) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      try {
        for (int i = 0; i < 20; ++i) write_file_atomically(target, std::string(4096, char('a' + k)));
      } catch (...) {
        ::_exit(1);
      }
      ::_exit(0);
    }
    kids.push_back(pid);
  }
  for (pid_t pid : kids) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  }
  const std::string text = slurp(target);
  ASSERT_EQ(text.size(), 4096u);
  EXPECT_EQ(text, std::string(4096, text[0]));
  EXPECT_EQ(d.names().size(), 1u);
  // concurrent LAMMPS exports to one file (before: all through the one name OUT.tmp)
  const std::string data = d.file("same.data");
  kids.clear();
  for (int k = 0; k < 6; ++k) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      try {
        for (int i = 0; i < 10; ++i) write_lammps_data(data, packing(300 + 50 * k));
      } catch (...) {
        ::_exit(1);
      }
      ::_exit(0);
    }
    kids.push_back(pid);
  }
  for (pid_t pid : kids) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "a concurrent export failed";
  }
  const std::size_t n = read_lammps_data(data).size();
  EXPECT_EQ((n - 300) % 50, 0u) << n;
  EXPECT_EQ(d.names().size(), 2u);
}

// The final file has the usual permissions (umask applied), not mkstemp's 0600.
TEST(AtomicWrite, FinalFileHasNormalPermissions) {
  TempDir d;
  const mode_t old = ::umask(022);
  write_file_atomically(d.file("p.txt"), "x");
  write_snapshot(d.file("p.h5"), packing(3));
  ::umask(old);
  for (const char* n : {"p.txt", "p.h5"}) {
    struct stat st{};
    ASSERT_EQ(::stat(d.file(n).c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0644u) << n;
  }
}

TEST(AtomicWrite, UncommittedWriteLeavesNothingAndKeepsTheOldFile) {
  TempDir d;
  const std::string p = d.file("keep.txt");
  write_file_atomically(p, "old");
  {
    AtomicFile f(p);
    f.write("new, never committed");
  }
  EXPECT_EQ(slurp(p), "old");
  EXPECT_EQ(d.names().size(), 1u);
  EXPECT_THROW(write_file_atomically(d.file("no/such/dir/x"), "x"), std::runtime_error);
  EXPECT_THROW(write_file_atomically(d.path.string(), "x"), std::runtime_error);  // a directory
}
