// Progress line on a terminal (stage, nu, rate, ETA); silent when stderr is not a terminal.
// When the environment variable GRANMIX_PROGRESS_FILE names a file, the same figures are also
// written there as one JSON line (at each new stage and at most once a second, replaced by
// rename, never half written): `granmix sweep` sets it for each child run and reads it back
// to show the progress of every running job (src/protocol/sweep.cpp).
#pragma once
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "granmix/protocol.hpp"

namespace granmix {

inline std::string format_duration(double s) {
  if (!(s >= 0) || s > 1e7) return "?";
  char buf[32];
  if (s < 60) std::snprintf(buf, sizeof buf, "%.0fs", s);
  else if (s < 3600) std::snprintf(buf, sizeof buf, "%dm%02ds", int(s) / 60, int(s) % 60);
  else std::snprintf(buf, sizeof buf, "%dh%02dm", int(s) / 3600, (int(s) % 3600) / 60);
  return buf;
}

class ProgressLine final : public Observer {
 public:
  ProgressLine(std::string label, bool enabled) : label_(std::move(label)), enabled_(enabled && ::isatty(STDERR_FILENO)) {
    if (const char* f = std::getenv("GRANMIX_PROGRESS_FILE")) file_ = f;
  }
  ~ProgressLine() override { finish(); }
  void sample(const System& sys, const std::string& stage, double fraction) override {
    if (!file_.empty()) write_file(sys, stage, fraction);
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_print_ < std::chrono::milliseconds(500)) return;
    if (stage != stage_) { stage_ = stage; stage_start_ = now; stage_step0_ = sys.step; }
    const double el = std::chrono::duration<double>(now - stage_start_).count();
    const double rate = el > 0 ? double(sys.step - stage_step0_) / el : 0.0;
    const double eta = (fraction > 0.001 && fraction <= 1.0) ? el * (1.0 - fraction) / fraction : -1.0;
    std::fprintf(stderr, "\r\033[K%s %-14s nu=%.4f  %4.0f%%  %.3g steps/s  stage ETA %s", label_.c_str(),
                 stage.c_str(), sys.volume_fraction(), 100.0 * std::max(0.0, fraction), rate, format_duration(eta).c_str());
    std::fflush(stderr);
    last_print_ = now;
    printed_ = true;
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
    if (enabled_ && printed_) { std::fprintf(stderr, "\n"); printed_ = false; }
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

  std::string file_;  ///< GRANMIX_PROGRESS_FILE, empty: none
  std::string fstage_;
  std::chrono::steady_clock::time_point fstage_start_{}, flast_{};
  std::int64_t fstage_step0_ = 0;
  std::string label_;
  bool enabled_;
  bool printed_ = false;
  std::string stage_;
  std::chrono::steady_clock::time_point stage_start_{}, last_print_{};
  std::int64_t stage_step0_ = 0;
};

}  // namespace granmix
