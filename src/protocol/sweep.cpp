// granmix sweep: one child process `granmix run` per (n_b, seed), cfg.sweep.jobs at a time.
// Each child checkpoints its own run directory, so killing the sweep at any moment loses at
// most the stage in progress; a finished run (states.csv and run.json exist) of the
// configuration the sweep gives its slot is never recomputed, and one of another
// configuration is an error (or, with --rerun-changed, moved aside and run again). The sweep
// holds OUT/.lock while it runs; every child holds its own run directory's lock.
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
#include <optional>

#include "granmix/atomic_file.hpp"
#include "granmix/run.hpp"
#include "progress.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace granmix {

void run_sweep(const RunConfig& cfg, const std::string& outdir, const std::string& exe, const RunOptions& opt) {
  // --combine-only takes no lock: it tables the finished runs of a sweep that may still be
  // running (and writes only OUT/states.csv, atomically)
  std::optional<DirLock> lock;
  if (!opt.combine_only) {
    fs::create_directories(outdir);
    lock.emplace(outdir);
  }
  struct Job {
    int n_b;
    std::uint64_t seed;
    std::string dir;
  };
  auto slot_config = [&](const Job& j) {
    RunConfig c = cfg;
    c.mixture.n_b = j.n_b;
    c.mixture.seed = j.seed;
    return c;
  };
  std::vector<Job> todo, all;
  for (int nb : cfg.sweep.n_b)
    for (auto seed : cfg.sweep.seeds)
      all.push_back({nb, seed, (fs::path(outdir) / "runs" / ("nb" + std::to_string(nb) + "_seed" + std::to_string(seed))).string()});
  // every slot that holds results must hold this sweep's configuration for it (compared as
  // parsed by this build, like `run` does), whether it is finished or not
  std::string stale;
  std::size_t n_stale = 0;
  for (const auto& j : all) {
    if (!fs::exists(j.dir) || !run_has_results(j.dir)) continue;
    RunConfig want = slot_config(j);
    want.sweep = SweepConfig{};
    const auto diff = stored_config_differences(j.dir, want);
    if (diff.empty()) continue;
    if (opt.rerun_changed && !opt.combine_only) {
      std::string aside;
      {
        DirLock held(j.dir);  // not while a run writes there
        aside = move_aside(j.dir, "stale");
      }
      std::fprintf(stderr, "sweep: %s holds a run of another configuration (%s): moved to %s, running it again\n",
                   j.dir.c_str(), join_differences(diff).c_str(), aside.c_str());
      continue;
    }
    ++n_stale;
    stale += "\n  " + j.dir + ": " + join_differences(diff);
  }
  if (n_stale)
    throw std::runtime_error(
        "sweep: " + std::to_string(n_stale) + " run director" + (n_stale == 1 ? "y holds" : "ies hold") +
        " results of another configuration than this sweep gives them (stored -> this sweep):" + stale +
        (opt.combine_only ? "\nnone was combined; use another --out"
                          : "\nrerun with --rerun-changed to move them aside (renamed DIR.stale-<time>, not deleted) "
                            "and compute them again, or use another --out"));
  std::size_t finished = 0;
  for (const auto& j : all) {
    if (run_is_finished(j.dir)) ++finished;
    else if (!opt.combine_only) todo.push_back(j);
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
    const std::string cpath = fs::absolute(fs::path(j.dir) / "input.toml").string();
    write_file_atomically(cpath, to_toml(slot_config(j)));
    // absolute paths and --out=: a directory named like an option stays a path
    const std::string out_arg = "--out=" + fs::absolute(j.dir).string();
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
      ::execl(exe.c_str(), exe.c_str(), "run", out_arg.c_str(), "--quiet", "--", cpath.c_str(), (char*)nullptr);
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
    if (!run_is_finished(j.dir)) continue;
    for (auto& r : read_rows_csv((fs::path(j.dir) / "states.csv").string())) rows.push_back(r);
  }
  std::sort(rows.begin(), rows.end(), [](const json& a, const json& b) {
    auto key = [](const json& r) {
      return std::make_tuple(r.value("N_B_total", 0.0), r.value("seed", 0.0), -r.value("nu", 0.0));
    };
    return key(a) < key(b);
  });
  fs::create_directories(outdir);
  write_rows_csv((fs::path(outdir) / "states.csv").string(), rows, state_columns());
  if (failed) throw std::runtime_error("sweep: " + std::to_string(failed) + " run(s) failed (see runs/*/log.txt); rerun the same command to retry them");
}

}  // namespace granmix
