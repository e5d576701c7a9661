// Progress line on a terminal (stage, nu, rate, ETA); silent when stderr is not a terminal.
#pragma once
#include <unistd.h>

#include <chrono>
#include <cstdio>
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
  ProgressLine(std::string label, bool enabled) : label_(std::move(label)), enabled_(enabled && ::isatty(STDERR_FILENO)) {}
  ~ProgressLine() override { finish(); }
  void sample(const System& sys, const std::string& stage, double fraction) override {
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
  void finish() {
    if (enabled_ && printed_) { std::fprintf(stderr, "\n"); printed_ = false; }
  }

 private:
  std::string label_;
  bool enabled_;
  bool printed_ = false;
  std::string stage_;
  std::chrono::steady_clock::time_point stage_start_{}, last_print_{};
  std::int64_t stage_step0_ = 0;
};

}  // namespace granmix
