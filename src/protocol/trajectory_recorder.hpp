// The observer that records a run's trajectory (output.trajectory_every, docs/user-guide.md
// "Trajectories"): at the p-V samples, the first sample at or after each multiple of the
// interval becomes a frame of the H5MD trajectory (include/granmix/trajectory.hpp).
#pragma once
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "granmix/protocol.hpp"
#include "granmix/trajectory.hpp"

namespace granmix {

class TrajectoryRecorder final : public Observer {
 public:
  /// `interval` in s (> 0).
  TrajectoryRecorder(std::string h5_path, double interval) : writer_(std::move(h5_path)), interval_(interval) {}
  void sample(const System& sys, const std::string& stage, double /*fraction*/) override {
    if (!loaded_) {  // the frames an earlier attempt of this run left (resume)
      try {
        times_ = writer_.frame_times();
      } catch (const std::exception&) {
        times_.clear();  // unreadable: append() moves it aside
      }
      loaded_ = true;
    }
    const double t = sys.time;
    while (!times_.empty() && times_.back() >= t) times_.pop_back();  // dropped by append()
    if (!times_.empty() && std::floor(t / interval_) <= std::floor(times_.back() / interval_)) return;
    Snapshot s = sys.snapshot();
    s.stage = stage;
    writer_.append(s);
    times_.push_back(t);
  }
  /// The XDMF files list every frame recorded so far (called when the recorded stages end).
  void flush() { writer_.flush_xdmf(); }

 private:
  TrajectoryWriter writer_;
  double interval_;
  bool loaded_ = false;
  std::vector<double> times_;
};

}  // namespace granmix
