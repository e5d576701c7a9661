// granmix sweep: one child process `granmix run` per (n_b, seed), cfg.sweep.jobs at a time.
// Each child checkpoints its own run directory, so killing the sweep at any moment loses at
// most the stage in progress; a finished run (its states.csv exists) is never recomputed.
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>

#include "granmix/run.hpp"
#include "progress.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace granmix {

void run_sweep(const RunConfig& cfg, const std::string& outdir, const std::string& exe, const RunOptions& opt) {
  fs::create_directories(fs::path(outdir) / "runs");
  struct Job {
    int n_b;
    std::uint64_t seed;
    std::string dir;
  };
  std::vector<Job> todo, all;
  std::size_t finished = 0;
  for (int nb : cfg.sweep.n_b)
    for (auto seed : cfg.sweep.seeds) {
      const std::string dir = (fs::path(outdir) / "runs" / ("nb" + std::to_string(nb) + "_seed" + std::to_string(seed))).string();
      all.push_back({nb, seed, dir});
      if (fs::exists(fs::path(dir) / "states.csv")) ++finished;
      else if (!opt.combine_only) todo.push_back(all.back());
    }
  // longest first: the cost grows with n_b (more particles and a smaller time step)
  const bool longest_first = cfg.sweep.order == "longest-first";
  std::stable_sort(todo.begin(), todo.end(),
                   [&](const Job& a, const Job& b) { return longest_first ? a.n_b > b.n_b : a.n_b < b.n_b; });
  const bool tty = opt.progress && ::isatty(STDERR_FILENO);
  std::fprintf(stderr, "sweep: %zu runs, %zu finished, %zu to do, %d at a time%s\n", all.size(), finished, todo.size(),
               cfg.sweep.jobs, opt.combine_only ? " (--combine-only: none started)" : "");
  std::map<pid_t, Job> running;
  std::size_t next = 0, done = 0, failed = 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto launch = [&](const Job& j) {
    fs::create_directories(j.dir);
    RunConfig c = cfg;
    c.mixture.n_b = j.n_b;
    c.mixture.seed = j.seed;
    const std::string cpath = (fs::path(j.dir) / "input.toml").string();
    {
      std::ofstream o(cpath);
      o << to_toml(c);
    }
    const std::string log = (fs::path(j.dir) / "log.txt").string();
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error("sweep: fork failed");
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // a killed sweep takes its runs with it
      if (::getppid() != parent) ::_exit(1);
      std::FILE* f = std::freopen(log.c_str(), "a", stdout);
      (void)f;
      ::dup2(STDOUT_FILENO, STDERR_FILENO);
      ::execl(exe.c_str(), exe.c_str(), "run", cpath.c_str(), "--out", j.dir.c_str(), "--quiet", (char*)nullptr);
      ::_exit(127);
    }
    running[pid] = j;
  };
  while (next < todo.size() || !running.empty()) {
    while (next < todo.size() && int(running.size()) < cfg.sweep.jobs) launch(todo[next++]);
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) break;
    auto it = running.find(pid);
    if (it == running.end()) continue;
    const Job j = it->second;
    running.erase(it);
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    ok ? ++done : ++failed;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "%ssweep: n_b=%d seed=%llu %s (%zu/%zu done, %.0f s elapsed)%s\n", tty ? "\r\033[K" : "", j.n_b,
                 (unsigned long long)j.seed, ok ? "finished" : "FAILED, see log.txt", done, todo.size(), el, "");
    if (!ok) {
      std::ifstream lf(fs::path(j.dir) / "log.txt");
      std::string line, last;
      while (std::getline(lf, line)) if (!line.empty()) last = line;
      std::fprintf(stderr, "  %s\n", last.c_str());
    }
  }
  // combine every finished run
  std::vector<json> rows;
  for (const auto& j : all) {
    const fs::path p = fs::path(j.dir) / "states.csv";
    if (!fs::exists(p)) continue;
    for (auto& r : read_rows_csv(p.string())) rows.push_back(r);
  }
  std::sort(rows.begin(), rows.end(), [](const json& a, const json& b) {
    auto key = [](const json& r) {
      return std::make_tuple(r.value("N_B_total", 0.0), r.value("seed", 0.0), -r.value("nu", 0.0));
    };
    return key(a) < key(b);
  });
  write_rows_csv((fs::path(outdir) / "states.csv").string(), rows, state_columns());
  if (failed) throw std::runtime_error("sweep: " + std::to_string(failed) + " run(s) failed (see runs/*/log.txt); rerun the same command to retry them");
}

}  // namespace granmix
