// What a run tells a person while it works (private to src/protocol):
// - RunLog: DIR/log.txt, one timestamped line per event (start or resume, each stage, every
//   30 s of a stage, each finished state, the end, an interruption), appended across sessions;
//   the same lines go to stderr when it is not a terminal (sbatch, nohup) and --quiet is off.
// - ProgressLine: the observer that makes the stage lines (stage, nu, pressure, rate, stage and
//   run ETA) and, on a terminal, one line rewritten in place every 0.5 s.
// - InterruptNote: on SIGINT / SIGTERM, says what the run directory keeps, then lets the
//   signal end the process as before.
// The line format is documented in docs/format.md ("log.txt").
// When the environment variable GRANMIX_PROGRESS_FILE names a file, ProgressLine also writes the
// figures there as one JSON line (at each new stage and at most once a second, replaced by
// rename, never half written): `granmix sweep` sets it for each child run and reads it back to
// show the progress of every running job (src/protocol/sweep.cpp).
#pragma once
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

#include "granmix/protocol.hpp"
#include "granmix/threads.hpp"
#include "granmix/system.hpp"

namespace granmix {

inline std::string format_duration(double s) {
  if (!(s >= 0) || s > 1e7) return "?";
  char buf[32];
  if (s < 60) std::snprintf(buf, sizeof buf, "%.0fs", s);
  else if (s < 3600) std::snprintf(buf, sizeof buf, "%dm%02ds", int(s) / 60, int(s) % 60);
  else std::snprintf(buf, sizeof buf, "%dh%02dm", int(s) / 3600, (int(s) % 3600) / 60);
  return buf;
}

/// Now as "2026-12-16T08:50:00Z" (UTC, to the second): the stamp of every log line.
inline std::string utc_now_text() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

/// DIR/log.txt, opened for appending (O_APPEND: each line is one write, so lines of processes
/// sharing the file, as a sweep and its run do, never overwrite each other).
class RunLog {
 public:
  /// `echo`: also write the lines to stderr when it is not a terminal (not --quiet).
  RunLog(const std::string& path, bool echo) : path_(path) {
    struct stat st {};
    created_ = ::stat(path.c_str(), &st) != 0;
    fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
    struct stat a {}, b {};
    // a sweep sends its run's stderr into this very file: write each line once
    stderr_is_log_ = fd_ >= 0 && ::fstat(fd_, &a) == 0 && ::fstat(STDERR_FILENO, &b) == 0 && a.st_dev == b.st_dev &&
                     a.st_ino == b.st_ino;
    tty_ = ::isatty(STDERR_FILENO);
    echo_ = echo && !tty_;
  }
  ~RunLog() {
    if (fd_ >= 0) ::close(fd_);
  }
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;

  /// One line "<UTC time> <text>" to log.txt, and to stderr when echoing (or `always`: a
  /// message a person must see, e.g. where a run resumes from, even with --quiet).
  void line(const std::string& text, bool always = false) const {
    const std::string l = utc_now_text() + " " + text + "\n";
    const bool to_stderr = echo_ || always || stderr_is_log_;
    if (fd_ >= 0 && !(stderr_is_log_ && to_stderr)) write_all(fd_, l);
    if (to_stderr) {
      if (tty_) write_all(STDERR_FILENO, "\r\033[K");
      write_all(STDERR_FILENO, l);
    }
  }
  /// To log.txt only (a message the caller prints on stderr itself); skipped when stderr is
  /// log.txt, which then gets it from the caller.
  void note(const std::string& text) const {
    if (fd_ >= 0 && !stderr_is_log_) write_all(fd_, utc_now_text() + " " + text + "\n");
  }
  int fd() const { return fd_; }
  bool stderr_is_log() const { return stderr_is_log_; }
  bool echoes() const { return echo_; }
  /// This process created log.txt (a failed start removes it again).
  bool created() const { return created_; }
  const std::string& path() const { return path_; }

 private:
  static void write_all(int fd, const std::string& s) {
    std::size_t off = 0;
    while (off < s.size()) {
      const ssize_t n = ::write(fd, s.data() + off, s.size() - off);
      if (n <= 0) return;
      off += std::size_t(n);
    }
  }
  std::string path_;
  int fd_ = -1;
  bool created_ = false, stderr_is_log_ = false, tty_ = false, echo_ = false;
};

/// Stage lines for log.txt (and stderr off a terminal), the progress line on a terminal, and
/// the ETA of the stage and of the whole run.
///
/// The run ETA adds the dynamics still to do (simulated seconds of randomize, prepare, relax
/// nu_0, load and unload, at the simulated-time rate measured so far) and the states still to
/// relax and measure (at the mean wall time of those finished in this session; before the first
/// one, "+ N states" says that part is not yet known).
class ProgressLine final : public Observer {
 public:
  /// `terminal`: the line rewritten in place when stderr is a terminal; `log`: where the stage
  /// lines go (none: no lines); `r_a` for the reduced pressure p_n.
  ProgressLine(std::string label, bool terminal, const RunLog* log = nullptr, double r_a = 0)
      : label_(std::move(label)), tty_(terminal && ::isatty(STDERR_FILENO)), log_(log), r_a_(r_a) {
    if (const char* f = std::getenv("GRANMIX_PROGRESS_FILE")) file_ = f;
    if (const char* f = std::getenv("GRANMIX_THREADS_FILE")) threads_file_ = f;
  }
  ~ProgressLine() override { finish(); }

  /// The work still to do: simulated seconds of the dynamic stages, and states to measure.
  void plan(double dynamics_seconds, int states) {
    dyn_todo_ = dynamics_seconds;
    states_todo_ = states;
    state_t0_ = std::chrono::steady_clock::now();
  }
  /// A state's relaxation and measurement begin (FIRE relaxations make no stage lines).
  void state_started(const std::string& tag) {
    if (!log_) return;
    log_->line(label_ + " state " + tag + " start (" + std::to_string(states_done_ + 1) + " of " +
               std::to_string(states_todo_) + " this session: relax and measure); run ETA " + run_eta_string());
  }
  /// A state finished (its row written): for the run ETA, and a log line.
  void state_done(const std::string& tag) {
    const auto now = std::chrono::steady_clock::now();
    state_wall_ += std::chrono::duration<double>(now - state_t0_).count();
    ++states_done_;
    state_t0_ = now;
    if (log_) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s state %s finished (%d of %d this session)%s%s", label_.c_str(), tag.c_str(),
                    states_done_, states_todo_, states_done_ < states_todo_ ? "; run ETA " : "",
                    states_done_ < states_todo_ ? format_duration(run_eta()).c_str() : "");
      log_->line(buf);
    }
  }
  /// Simulated time of the dynamics begins counting for the states here (they follow them).
  void dynamics_done() {
    in_dynamics_ = false;
    dyn_todo_ = dyn_done_;
    state_t0_ = std::chrono::steady_clock::now();
  }

  void sample(const System& sys, const std::string& stage, double fraction) override {
    if (!file_.empty()) write_file(sys, stage, fraction);
    if (!threads_file_.empty()) follow_threads_file();
    const auto now = std::chrono::steady_clock::now();
    const bool new_stage = stage != stage_;
    // a stage run in pieces (the unloading, one deform_to per captured state) restarts its
    // fraction: the stage ETA is that of the piece
    if (new_stage || fraction < last_fraction_) stage_start_ = now, stage_step0_ = sys.step;
    last_fraction_ = fraction;
    if (new_stage) {
      stage_ = stage;
      last_log_ = now;
    }
    // simulated time of the dynamics done (a stage continues the previous System's clock or
    // restarts it: only forward steps within one stage count)
    const bool dyn = is_dynamics(stage);
    if (dyn && !new_stage && sys.time > last_time_) dyn_done_ += sys.time - last_time_, dyn_wall_ += seconds(now - last_sample_);
    last_time_ = sys.time;
    last_sample_ = now;
    const bool log_due = log_ && (new_stage || now - last_log_ >= std::chrono::seconds(30));
    const bool tty_due = tty_ && now - last_print_ >= std::chrono::milliseconds(500);
    if (!log_due && !tty_due) return;
    const double el = seconds(now - stage_start_);
    const double rate = el > 0 ? double(sys.step - stage_step0_) / el : 0.0;
    const double stage_eta = (fraction > 0.001 && fraction <= 1.0) ? el * (1.0 - fraction) / fraction : -1.0;
    const double P = (sys.stats(), sys.pressure());  // stats() first: measured now if stale
    const double p_n = r_a_ > 0 ? with_law(sys.contact_law(), [&](const auto& l) { return l.reduced(P, r_a_); }) : NAN;
    const std::string run_eta_text = run_eta_string();
    if (log_due) {
      char buf[320];
      if (new_stage)  // no rate or stage ETA yet
        std::snprintf(buf, sizeof buf, "%s stage=%s start nu=%.4f P=%.4g Pa p_n=%.4g run ETA %s", label_.c_str(),
                      stage.c_str(), sys.volume_fraction(), P, p_n, run_eta_text.c_str());
      else
        std::snprintf(buf, sizeof buf, "%s stage=%s nu=%.4f P=%.4g Pa p_n=%.4g %.0f%% %.3g steps/s stage ETA %s run ETA %s",
                      label_.c_str(), stage.c_str(), sys.volume_fraction(), P, p_n, 100.0 * std::max(0.0, fraction),
                      rate, format_duration(stage_eta).c_str(), run_eta_text.c_str());
      log_->line(buf);
      last_log_ = now;
    }
    if (tty_due) {
      std::fprintf(stderr, "\r\033[K%s %-14s nu=%.4f p_n=%.3g %4.0f%%  %.3g steps/s  stage ETA %s  run ETA %s",
                   label_.c_str(), stage.c_str(), sys.volume_fraction(), p_n, 100.0 * std::max(0.0, fraction), rate,
                   format_duration(stage_eta).c_str(), run_eta_text.c_str());
      std::fflush(stderr);
      last_print_ = now;
      printed_ = true;
    }
  }
  /// A stage that does not sample through the observers (a FIRE relaxation): its name and
  /// volume fraction go to the progress file, its ETA unknown.
  void begin_stage(const std::string& stage, double nu) {
    if (file_.empty()) return;
    fstage_ = stage;
    fstage_start_ = flast_ = std::chrono::steady_clock::now();
    write_record(stage, nu, 0.0, 0.0, -1.0, 0.0);
  }
  void finish() {
    if (tty_ && printed_) { std::fprintf(stderr, "\n"); printed_ = false; }
  }
  /// The seconds the run still needs (a lower bound before the first state is finished).
  double run_eta() const {
    double t = 0;
    if (dyn_todo_ > dyn_done_) t += dyn_done_ > 0 && dyn_wall_ > 0 ? (dyn_todo_ - dyn_done_) * dyn_wall_ / dyn_done_ : NAN;
    const int left = states_todo_ - states_done_;
    if (left > 0 && states_done_ > 0) {
      const double per_state = state_wall_ / states_done_;
      // the state under way has been running since state_t0_
      t += std::max(0.0, left * per_state - (in_dynamics_ ? 0.0 : seconds(std::chrono::steady_clock::now() - state_t0_)));
    }
    return t;
  }

 private:
  /// {"stage": ..., "nu": ..., "fraction": ..., "stage_elapsed_s": ..., "stage_eta_s": ...,
  /// "steps_per_s": ...} into file_ (stage_eta_s is -1 when unknown).
  void write_file(const System& sys, const std::string& stage, double fraction) {
    const auto now = std::chrono::steady_clock::now();
    const bool new_stage = stage != fstage_;
    if (!new_stage && now - flast_ < std::chrono::seconds(1)) return;
    if (new_stage) { fstage_ = stage; fstage_start_ = now; fstage_step0_ = sys.step; }
    const double el = std::chrono::duration<double>(now - fstage_start_).count();
    const double rate = el > 0 ? double(sys.step - fstage_step0_) / el : 0.0;
    const double eta = (fraction > 0.001 && fraction <= 1.0) ? el * (1.0 - fraction) / fraction : -1.0;
    write_record(stage, sys.volume_fraction(), fraction, el, eta, rate);
    flast_ = now;
  }
  /// Written to file_.tmp.<pid>, then renamed. A failed write is ignored: progress is advice,
  /// never a reason to stop a run.
  void write_record(const std::string& stage, double nu, double fraction, double elapsed, double eta, double rate) {
    std::string name;
    for (char ch : stage) if (ch != '"' && ch != '\\' && ch >= ' ') name += ch;
    const std::string tmp = file_ + ".tmp." + std::to_string(::getpid());
    if (std::FILE* f = std::fopen(tmp.c_str(), "w")) {
      const int n = std::fprintf(f,
                                 "{\"stage\": \"%s\", \"nu\": %.6f, \"fraction\": %.4f, \"stage_elapsed_s\": %.1f, "
                                 "\"stage_eta_s\": %.1f, \"steps_per_s\": %.4g}\n",
                                 name.c_str(), nu, std::max(0.0, fraction), elapsed, eta, rate);
      const bool ok = std::fclose(f) == 0 && n > 0;
      if (!ok || std::rename(tmp.c_str(), file_.c_str()) != 0) std::remove(tmp.c_str());
    }
  }

  /// The thread count a sweep gives this run (GRANMIX_THREADS_FILE: one integer), read at most
  /// once a second: the sweep raises it when runs finish and cores come free. The results do
  /// not depend on it.
  void follow_threads_file() {
    const auto now = std::chrono::steady_clock::now();
    if (now - threads_checked_ < std::chrono::seconds(1)) return;
    threads_checked_ = now;
    if (std::FILE* f = std::fopen(threads_file_.c_str(), "r")) {
      int n = 0;
      if (std::fscanf(f, "%d", &n) == 1 && n >= 1 && n <= 4096 && n != thread_count()) set_thread_count(n);
      std::fclose(f);
    }
  }
  std::string threads_file_;
  std::chrono::steady_clock::time_point threads_checked_{};
  std::string file_;  ///< GRANMIX_PROGRESS_FILE, empty: none
  std::string fstage_;
  std::chrono::steady_clock::time_point fstage_start_{}, flast_{};
  std::int64_t fstage_step0_ = 0;
  static double seconds(std::chrono::steady_clock::duration d) { return std::chrono::duration<double>(d).count(); }
  static bool is_dynamics(const std::string& s) {
    return s == "randomize" || s == "prepare" || s == "relax nu_0" || s == "load" || s == "unload";
  }
  /// "12m30s"; before the first state is finished "4m10s + 6 states" (the dynamics, and the
  /// states of unknown cost) or "? (6 states)" once only states are left.
  std::string run_eta_string() const {
    const int left = states_todo_ - states_done_;
    if (left <= 0 || states_done_ > 0) return format_duration(run_eta());
    const std::string n = std::to_string(left) + (left == 1 ? " state" : " states");
    return dyn_todo_ > dyn_done_ ? format_duration(run_eta()) + " + " + n : "? (" + n + ")";
  }
  std::string label_;
  bool tty_;
  const RunLog* log_;
  double r_a_;
  bool printed_ = false;
  std::string stage_;
  std::chrono::steady_clock::time_point stage_start_{}, last_print_{}, last_log_{}, last_sample_{}, state_t0_{};
  std::int64_t stage_step0_ = 0;
  double last_time_ = 0, last_fraction_ = 0;
  double dyn_todo_ = 0, dyn_done_ = 0, dyn_wall_ = 0, state_wall_ = 0;
  int states_todo_ = 0, states_done_ = 0;
  bool in_dynamics_ = true;
};

/// While it lives, SIGINT and SIGTERM write "interrupted: <what is kept>" to stderr and to
/// log.txt (async-signal-safe: write(2) of a prepared text), then end the process by the same
/// signal as before (its default action), so a parent sees the same exit.
class InterruptNote {
 public:
  explicit InterruptNote(const RunLog& log) {
    log_fd() = log.stderr_is_log() ? -1 : log.fd();
    struct sigaction sa {};
    sa.sa_handler = &InterruptNote::on_signal;
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGINT, &sa, &old_int_);
    ::sigaction(SIGTERM, &sa, &old_term_);
  }
  ~InterruptNote() {
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
    log_fd() = -1;
  }
  InterruptNote(const InterruptNote&) = delete;
  InterruptNote& operator=(const InterruptNote&) = delete;

  /// What the directory keeps from now on ("checkpoint/prepared.h5; 2 of 6 states"): the text
  /// after "kept in DIR: ".
  void kept(const std::string& dir, const std::string& what) {
    const std::string text = "granmix: interrupted: kept in " + dir + ": " + what +
                             "; run the same command again to resume from there\n";
    const int next = 1 - current();
    std::snprintf(buffer(next), kSize, "%s", text.c_str());
    current() = next;  // the handler reads only the buffer that is complete
  }

 private:
  static constexpr std::size_t kSize = 1024;
  static char* buffer(int i) {
    static char b[2][kSize] = {{0}, {0}};
    return b[i];
  }
  static volatile sig_atomic_t& current() {
    static volatile sig_atomic_t c = 0;
    return c;
  }
  static volatile sig_atomic_t& log_fd() {
    static volatile sig_atomic_t fd = -1;
    return fd;
  }
  /// "2026-12-16T08:50:00Z " from time(2) by integer arithmetic (strftime and gmtime are not
  /// async-signal-safe); days to a civil date as in H. Hinnant's days_from_civil inverse.
  static void stamp(char* out) {
    const long long t = (long long)std::time(nullptr);
    long long z = t / 86400 + 719468;
    const long long sod = t % 86400;
    const long long era = z / 146097, doe = z - era * 146097;
    const long long yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
    const long long doy = doe - (365 * yoe + yoe / 4 - yoe / 100), mp = (5 * doy + 2) / 153;
    const long long d = doy - (153 * mp + 2) / 5 + 1, m = mp < 10 ? mp + 3 : mp - 9, y = yoe + era * 400 + (m <= 2);
    const long long v[6] = {y, m, d, sod / 3600, sod % 3600 / 60, sod % 60};
    const char sep[6] = {'-', '-', 'T', ':', ':', 'Z'};
    int j = 0;
    for (int f = 0; f < 6; ++f) {
      const int width = f == 0 ? 4 : 2;
      for (int k = width - 1; k >= 0; --k) {
        long long x = v[f];
        for (int e = 0; e < k; ++e) x /= 10;
        out[j++] = char('0' + x % 10);
      }
      out[j++] = sep[f];
    }
    out[j++] = ' ';
    out[j] = 0;
  }
  static void on_signal(int sig) {
    char line[kSize + 64];
    stamp(line);
    const std::size_t n0 = std::strlen(line);
    const char* msg = buffer(current());
    std::size_t n = std::strlen(msg);
    if (n0 + n > sizeof line - 1) n = sizeof line - 1 - n0;
    std::memcpy(line + n0, msg, n);
    ssize_t w = ::isatty(STDERR_FILENO) ? ::write(STDERR_FILENO, "\n", 1) : 0;
    w = ::write(STDERR_FILENO, line, n0 + n);
    if (log_fd() >= 0) w = ::write(log_fd(), line, n0 + n);
    (void)w;
    ::signal(sig, SIG_DFL);
    ::raise(sig);
  }
  struct sigaction old_int_ {}, old_term_ {};
};

}  // namespace granmix
