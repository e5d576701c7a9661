// granmix sweep: one child process `granmix run` per grid point and seed (sweep_grid), cfg.sweep.jobs at a time,
// or exactly one grid point (--point I: a task of a Slurm job array, docs/cluster.md).
// Each child checkpoints its own run directory, so killing the sweep (or one point) at any
// moment loses at most the stage in progress of the runs it had started; a finished run
// (states.csv and run.json exist) of the configuration the sweep gives its slot is never
// recomputed, and one of another configuration is an error (or, with --rerun-changed, moved
// aside and run again). The whole sweep holds OUT/.lock while it runs; a --point takes no lock
// on OUT (the points of one grid run at the same time, on any node that shares OUT); every
// child holds its own run directory's lock, so two processes never write one run directory.
// Each child writes its progress to DIR/progress.json (GRANMIX_PROGRESS_FILE, progress.hpp);
// the sweep reads it back and shows one line per running job.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <thread>

#include "granmix/atomic_file.hpp"
#include "granmix/run.hpp"
#include "granmix/threads.hpp"
#include "progress.hpp"
#include "run_dir.hpp"

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;

namespace granmix {

// ---- sweeps over any keys ----
namespace {
/// A value in a directory name: its TOML text without quotes, every character but
/// [A-Za-z0-9.+-] as '_' ("0.25", "hertz", "1e-05").
std::string name_value(const std::string& v) {
  std::string out;
  for (char ch : v) {
    if (ch == '"') continue;
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '.' ||
                    ch == '+' || ch == '-';
    out += ok ? ch : '_';
  }
  return out;
}
/// The name of a swept key in a directory name: its name without the section ("x_s"), or with
/// it ("material_law") when another section that can be swept (not [sweep]) has a key of that name.
std::string name_key(const std::string& full) {
  const std::string shortname = full.substr(full.find('.') + 1);
  int same = 0;
  for (const auto& k : config_keys()) same += shortname == k.name && std::string(k.section) != "sweep";
  if (same <= 1) return shortname;
  std::string s = full;
  for (auto& ch : s) if (ch == '.') ch = '_';
  return s;
}
}  // namespace

RunConfig sweep_point_config(const RunConfig& cfg, const SweepPoint& p) {
  RunConfig c = with_settings(cfg, p.settings);
  c.mixture.seed = p.seed;
  return c;
}

std::vector<SweepPoint> sweep_grid(const RunConfig& cfg, const std::string& outdir) {
  std::vector<SweepPoint> all;
  for (const auto& settings : sweep_settings(cfg.sweep)) {
    const RunConfig point = with_settings(cfg, settings);
    std::string stem;
    if (cfg.sweep.n_b_grid()) stem = "nb" + std::to_string(point.mixture.n_b);
    else
      for (const auto& x : settings) stem += (stem.empty() ? "" : "_") + name_key(x.key) + name_value(x.value);
    for (auto seed : cfg.sweep.seeds) {
      const std::string name = stem + "_seed" + std::to_string(seed);
      all.push_back({all.size(), point.mixture.n_b, seed, (fs::path(outdir) / "runs" / name).string(), settings,
                     std::size_t(point.mixture.n_a) + std::size_t(point.mixture.n_b)});
    }
  }
  return all;
}
// ---- end sweeps over any keys ----

std::string sweep_point_status(const SweepPoint& p) {
  if (run_is_finished(p.dir)) return "finished";
  if (fs::exists(p.dir) && run_has_results(p.dir)) return "partial";
  return "todo";
}

namespace {

/// A swept value in the combined table: a number as a number, a string without its quotes,
/// a boolean as 1 or 0.
json point_value(const std::string& v) {
  if (v == "true") return 1.0;
  if (v == "false") return 0.0;
  if (!v.empty() && v.front() == '"') return v.substr(1, v.size() - 2);
  char* end = nullptr;
  const double d = std::strtod(v.c_str(), &end);
  return end && *end == '\0' ? json(d) : json(v);
}

/// Every point whose directory holds results must hold this sweep's configuration for it
/// (compared as parsed by this build, like `run` does), whether it is finished or not. With
/// --rerun-changed (and not --combine-only) such a directory is moved aside instead.
void check_points(const RunConfig& cfg, const std::vector<SweepPoint>& points, const RunOptions& opt) {
  std::string stale;
  std::size_t n_stale = 0;
  for (const auto& p : points) {
    if (!fs::exists(p.dir) || !run_has_results(p.dir)) continue;
    RunConfig want = sweep_point_config(cfg, p);
    want.sweep = SweepConfig{};
    const auto diff = stored_config_differences(p.dir, want);
    if (diff.empty()) continue;
    if (opt.rerun_changed && !opt.combine_only) {
      std::string aside;
      {
        DirLock held(p.dir);  // not while a run writes there
        aside = move_aside(p.dir, "stale");
      }
      std::fprintf(stderr, "sweep: %s holds a run of another configuration (%s): moved to %s, running it again\n",
                   p.dir.c_str(), join_differences(diff).c_str(), aside.c_str());
      continue;
    }
    ++n_stale;
    stale += "\n  " + p.dir + ": " + join_differences(diff);
  }
  if (n_stale)
    throw std::runtime_error(
        "sweep: " + std::to_string(n_stale) + " run director" + (n_stale == 1 ? "y holds" : "ies hold") +
        " results of another configuration than this sweep gives them (stored -> this sweep):" + stale +
        (opt.combine_only ? "\nnone was combined; use another --out"
                          : "\nrerun with --rerun-changed to move them aside (renamed DIR.stale-<time>, not deleted) "
                            "and compute them again, or use another --out"));
}

/// The last non-empty line of a run's log.txt.
std::string last_log_line(const SweepPoint& p) {
  std::ifstream lf(fs::path(p.dir) / "log.txt");
  std::string line, last;
  while (std::getline(lf, line))
    if (!line.empty()) last = line;
  return last;
}

/// The child runs of a sweep (or of one point) and what the user sees of them: one line per
/// running job (run directory, stage, nu, stage ETA) read from the jobs' progress.json,
/// redrawn in place on a terminal; elsewhere (a log, a Slurm output file) a line per event
/// (a run started, entered a stage, finished or failed).
class Children {
 public:
  Children(const RunConfig& cfg, std::string outdir, std::string exe, const RunOptions& opt)
      : cfg_(cfg), outdir_(std::move(outdir)), exe_(std::move(exe)), opt_(opt),
        tty_(opt.progress && ::isatty(STDERR_FILENO)), threads_(thread_count()) {}

  /// Runs the points, at most `jobs` at a time, in the given order; returns how many failed.
  std::size_t run(const std::vector<SweepPoint>& todo, int jobs) {
    std::size_t next = 0, done = 0, failed = 0;
    const auto t0 = std::chrono::steady_clock::now();
    const int at_once = std::max(1, std::min<int>(jobs, int(todo.size())));
    std::fprintf(stderr, "sweep: %d thread%s, %d run%s at a time with %d each; the last runs share the threads freed\n",
                 threads_, threads_ == 1 ? "" : "s", at_once, at_once == 1 ? "" : "s", std::max(1, threads_ / at_once));
    while (next < todo.size() || !running_.empty()) {
      while (next < todo.size() && int(running_.size()) < jobs) {
        // the threads divided between the runs that will run beside this one
        const int beside = std::min<int>(jobs, int(running_.size() + todo.size() - next));
        launch(todo[next++], std::max(1, threads_ / std::max(1, beside)));
      }
      int status = 0;
      const pid_t pid = ::waitpid(-1, &status, WNOHANG);
      if (pid < 0) break;
      if (pid == 0) {
        refresh();
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        continue;
      }
      auto it = running_.find(pid);
      if (it == running_.end()) continue;
      const SweepPoint p = it->second.point;
      running_.erase(it);
      if (next >= todo.size()) share_threads();
      const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      ok ? ++done : ++failed;
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      char line[512];
      std::snprintf(line, sizeof line, "sweep: [%zu] %s (%s) %s (%zu/%zu done, %.0f s elapsed)", p.index,
                    short_dir(p).c_str(), what(p).c_str(), ok ? "finished" : "FAILED, see its log.txt", done + failed,
                    todo.size(), el);
      std::string text = line;
      if (!ok) text += "\n  " + last_log_line(p);
      event(text, true);
    }
    clear_block();
    return failed;
  }

 private:
  struct Running {
    SweepPoint point;
    std::string stage;  ///< the last stage reported (non-terminal: a line when it changes)
    std::string line;   ///< what the terminal block shows for it
    int threads = 1;    ///< what its threads file says
  };

  /// "n_b=50 seed=1", or with the point's keys before: "mixture.x_s=0.1 n_b=63 seed=1"
  std::string what(const SweepPoint& p) const {
    std::string s;
    if (!cfg_.sweep.n_b_grid())
      for (const auto& x : p.settings) s += x.key + "=" + x.value + " ";
    return s + "n_b=" + std::to_string(p.n_b) + " seed=" + std::to_string(p.seed);
  }
  std::string short_dir(const SweepPoint& p) const { return fs::path(p.dir).lexically_relative(outdir_).string(); }

  /// Threads of the running jobs when no run is left to start: each takes its share of all,
  /// through its threads file (GRANMIX_THREADS_FILE, which the run reads at its samples; its
  /// results do not depend on the thread count, so it may change mid-run).
  void share_threads() {
    if (running_.empty()) return;
    const int per = std::max(1, threads_ / int(running_.size()));
    for (auto& [pid, r] : running_)
      if (r.threads != per) {
        write_file_atomically(threads_file(r.point), std::to_string(per) + "\n");
        r.threads = per;
      }
  }
  static std::string threads_file(const SweepPoint& p) { return fs::absolute(fs::path(p.dir) / "threads").string(); }

  void launch(const SweepPoint& p, int threads) {
    fs::create_directories(p.dir);
    const std::string cpath = fs::absolute(fs::path(p.dir) / "input.toml").string();
    write_file_atomically(cpath, to_toml(sweep_point_config(cfg_, p)));
    const std::string progress = fs::absolute(fs::path(p.dir) / "progress.json").string();
    // a finished or killed run's last report is not this run's (nor a temporary a killed
    // run left while it replaced the file)
    std::error_code ec;
    fs::remove(progress, ec);
    for (fs::directory_iterator it(p.dir, ec), end; !ec && it != end; it.increment(ec))
      if (it->path().filename().string().rfind("progress.json.tmp.", 0) == 0) fs::remove(it->path(), ec);
    // absolute paths and --out=: a directory named like an option stays a path
    std::vector<std::string> args{exe_, "run", "--out=" + fs::absolute(p.dir).string(), "--quiet",
                                  "--threads=" + std::to_string(threads)};
    write_file_atomically(threads_file(p), std::to_string(threads) + "\n");
    args.insert(args.end(), opt_.run_args.begin(), opt_.run_args.end());
    args.push_back("--");
    args.push_back(cpath);
    std::vector<std::string> env{"GRANMIX_PROGRESS_FILE=" + progress, "GRANMIX_THREADS_FILE=" + threads_file(p)};
    for (char** e = environ; *e; ++e)
      if (std::string(*e).rfind("GRANMIX_PROGRESS_FILE=", 0) != 0 && std::string(*e).rfind("GRANMIX_THREADS_FILE=", 0) != 0)
        env.emplace_back(*e);
    // everything the child needs is built before fork: after it, only async-signal-safe calls
    std::vector<char*> argv, envp;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    for (auto& e : env) envp.push_back(e.data());
    envp.push_back(nullptr);
    const std::string log = (fs::path(p.dir) / "log.txt").string();
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error("sweep: fork failed");
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // a killed sweep takes its runs with it
      if (::getppid() != parent) ::_exit(1);
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
      if (fd >= 0) {
        ::dup2(fd, STDOUT_FILENO);
        ::dup2(fd, STDERR_FILENO);
      }
      ::execve(argv[0], argv.data(), envp.data());
      ::_exit(127);
    }
    running_[pid] = {p, "", "", threads};
    if (opt_.progress)
      event("sweep: [" + std::to_string(p.index) + "] " + short_dir(p) + " (" + what(p) + ") started", false);
  }

  /// Reads every running job's progress.json; a line per new stage (non-terminal) or the
  /// redrawn block (terminal).
  void refresh() {
    if (!opt_.progress) return;
    bool changed = false;
    for (auto& [pid, r] : running_) {
      json j;
      try {
        j = json::parse(read_text((fs::path(r.point.dir) / "progress.json").string()));
      } catch (const std::exception&) {
        continue;  // not written yet (or being replaced): keep the last line
      }
      if (!j.is_object()) continue;
      const std::string stage = j.value("stage", std::string("?"));
      const double eta = j.value("stage_eta_s", -1.0);
      const double nu = j.value("nu", NAN), pct = 100.0 * j.value("fraction", 0.0);
      const std::string when = format_duration(eta);
      char buf[256];
      if (tty_) {
        std::snprintf(buf, sizeof buf, "  %-24s %-16s nu=%.4f %4.0f%%  stage ETA %s", short_dir(r.point).c_str(),
                      stage.c_str(), nu, pct, when.c_str());
        if (buf != r.line) changed = true;
        r.line = buf;
      } else if (stage != r.stage) {
        std::fprintf(stderr, "sweep: [%zu] %s %s nu=%.4f %.0f%% stage ETA %s\n", r.point.index,
                     short_dir(r.point).c_str(), stage.c_str(), nu, pct, when.c_str());
      }
      r.stage = stage;
    }
    if (tty_ && changed) {
      clear_block();
      draw_block();
    }
    std::fflush(stderr);
  }

  /// A line above the block (always when `always`, else only with progress shown).
  void event(const std::string& text, bool always) {
    if (!always && !opt_.progress) return;
    clear_block();
    std::fprintf(stderr, "%s\n", text.c_str());
    draw_block();
    std::fflush(stderr);
  }
  void clear_block() {
    for (; shown_ > 0; --shown_) std::fprintf(stderr, "\033[1A\r\033[K");
  }
  void draw_block() {
    if (!tty_) return;
    for (const auto& [pid, r] : running_)
      if (!r.line.empty()) {
        std::fprintf(stderr, "%s\n", r.line.c_str());
        ++shown_;
      }
  }

  const RunConfig& cfg_;
  std::string outdir_, exe_;
  const RunOptions& opt_;
  bool tty_;
  std::map<pid_t, Running> running_;
  int shown_ = 0;  ///< lines of the block on the terminal now
  int threads_;    ///< the sweep's threads (--threads, OMP_NUM_THREADS or every core)
};

}  // namespace

void run_sweep(const RunConfig& cfg, const std::string& outdir, const std::string& exe, const RunOptions& opt) {
  // --combine-only takes no lock: it tables the finished runs of a sweep that may still be
  // running (and writes only OUT/states.csv, atomically)
  std::optional<DirLock> lock;
  if (!opt.combine_only) {
    fs::create_directories(outdir);
    lock.emplace(outdir);
  }
  const std::vector<SweepPoint> all = sweep_grid(cfg, outdir);
  check_points(cfg, all, opt);
  std::vector<SweepPoint> todo;
  std::size_t finished = 0;
  for (const auto& p : all) {
    if (run_is_finished(p.dir)) ++finished;
    else if (!opt.combine_only) todo.push_back(p);
  }
  // longest first: the cost grows with n_b (more particles and a smaller time step); by the
  // particle count N_A + N_B (the same order for a grid of sweep.n_b)
  const bool longest_first = cfg.sweep.order == "longest-first";
  std::stable_sort(todo.begin(), todo.end(), [&](const SweepPoint& a, const SweepPoint& b) {
    return longest_first ? a.particles > b.particles : a.particles < b.particles;
  });
  std::fprintf(stderr, "sweep: %zu runs, %zu finished, %zu to do, %d at a time%s\n", all.size(), finished, todo.size(),
               cfg.sweep.jobs, opt.combine_only ? " (--combine-only: none started)" : "");
  const std::size_t failed = Children(cfg, outdir, exe, opt).run(todo, cfg.sweep.jobs);
  // combine every finished run
  std::vector<json> rows;
  std::string missing;
  std::size_t n_missing = 0;
  for (const auto& p : all) {
    if (!run_is_finished(p.dir)) {
      missing += (n_missing++ ? "," : "") + std::to_string(p.index);
      continue;
    }
    for (auto& r : read_rows_csv((fs::path(p.dir) / "states.csv").string())) {
      // ---- sweeps over any keys: a column per swept key, the point's value ----
      if (!cfg.sweep.n_b_grid()) {
        r["sweep_point"] = double(p.index);
        for (const auto& x : p.settings) r[x.key] = point_value(x.value);
      }
      rows.push_back(r);
    }
  }
  if (cfg.sweep.n_b_grid()) {
    std::sort(rows.begin(), rows.end(), [](const json& a, const json& b) {
      auto key = [](const json& r) {
        return std::make_tuple(r.value("N_B_total", 0.0), r.value("seed", 0.0), -r.value("nu", 0.0));
      };
      return key(a) < key(b);
    });
  } else {
    std::stable_sort(rows.begin(), rows.end(), [](const json& a, const json& b) {
      return std::make_tuple(a.value("sweep_point", 0.0), -a.value("nu", 0.0)) <
             std::make_tuple(b.value("sweep_point", 0.0), -b.value("nu", 0.0));
    });
  }
  std::vector<std::string> first;
  if (!cfg.sweep.n_b_grid()) {
    // the run's index, then the swept keys in the order of the grid (or of the points)
    first.push_back("sweep_point");
    for (const auto& s : sweep_settings(cfg.sweep))
      for (const auto& x : s)
        if (std::find(first.begin(), first.end(), x.key) == first.end()) first.push_back(x.key);
  }
  for (const auto& c : state_columns()) first.push_back(c);
  // ---- end sweeps over any keys ----
  fs::create_directories(outdir);
  write_rows_csv((fs::path(outdir) / "states.csv").string(), rows, first);
  if (opt.combine_only && n_missing)
    std::fprintf(stderr, "sweep: %zu of %zu runs not finished, left out of states.csv: --point %s (a Slurm array: "
                 "sbatch --array=%s ...)\n", n_missing, all.size(), missing.c_str(), missing.c_str());
  if (failed) throw std::runtime_error("sweep: " + std::to_string(failed) + " run(s) failed (see runs/*/log.txt); rerun the same command to retry them");
}

std::vector<json> run_sweep_point(const RunConfig& cfg, const std::string& outdir, const std::string& exe,
                                  std::size_t index, const RunOptions& opt) {
  const std::vector<SweepPoint> all = sweep_grid(cfg, outdir);
  if (index >= all.size())
    throw std::invalid_argument("--point " + std::to_string(index) + ": the grid of [sweep] has " +
                                std::to_string(all.size()) + " runs, numbered 0 to " + std::to_string(all.size() - 1) +
                                " (--list shows them)");
  const SweepPoint& p = all[index];
  check_points(cfg, {p}, opt);
  if (run_is_finished(p.dir)) {
    std::fprintf(stderr, "sweep: [%zu] %s is finished: nothing to do\n", p.index, p.dir.c_str());
  } else {
    RunOptions one = opt;
    one.combine_only = false;
    if (Children(cfg, outdir, exe, one).run({p}, 1))
      throw std::runtime_error("sweep: --point " + std::to_string(index) + " (" + p.dir +
                               ") failed (see its log.txt); run the same command again to resume it");
  }
  return read_rows_csv((fs::path(p.dir) / "states.csv").string());
}

}  // namespace granmix
