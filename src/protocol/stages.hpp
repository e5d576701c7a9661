// What every stage of a run shares (private to src/protocol): the System and Driver built
// from the configuration, the relaxation by protocol.relax_method, and the stage timings.
#pragma once
#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "granmix/config.hpp"
#include "granmix/fire.hpp"
#include "granmix/protocol.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/system.hpp"

namespace granmix {

/// The settings of a run's stages: detector, skin, mass scaling, time step, sampling and
/// relaxation criteria of cfg.protocol, in units of t_c(AA).
struct Stages {
  const RunConfig& cfg;
  double tc_aa;          // t_c(AA), s
  SystemOptions sysopt;
  std::vector<Observer*> observers;

  explicit Stages(const RunConfig& c, std::vector<Observer*> obs = {});
  /// The System of the state `s` (make_stage_system in run.hpp).
  System make_system(const Snapshot& s) const;
  /// A Driver of `sys` at protocol.dt_fraction, sampling every protocol.pv_every_tc, with the
  /// observers.
  Driver make_driver(System& sys) const;
  /// The damped relaxation's stopping test.
  RelaxCriteria criteria() const;
  /// FIRE down to max |F_i| / <|f_c|> <= residual_tol, within protocol.relax_max_tc.
  FireOptions fire_options(const Driver& d, double residual_tol) const;
  /// Relaxes the system of `d` by protocol.relax_method. The result's force_ratio is the
  /// residual the stopping test used (FIRE: max |F_i| / <|f_c|> over every particle and
  /// contact; damped: over the non-rattlers); `non_rattlers` gets the non-rattler one.
  RelaxResult relax(Driver& d, const std::string& stage, double& non_rattlers) const;
};

/// A relaxation as a row records it (times in t_c(AA) = tc).
nlohmann::json relax_json(const RelaxResult& r, double tc, double non_rattlers);

/// Wall seconds since t0.
double seconds_since(std::chrono::steady_clock::time_point t0);

/// Wall and CPU seconds per stage, written to checkpoint/timings.json at every lap: on a
/// shared machine the CPU time is the honest cost. An earlier session's timings (up to its
/// last checkpoint) are kept and this one's added.
class StageTimings {
 public:
  /// Reads the earlier session's timings from `path` (an invalid file is moved aside);
  /// `wall0` is when this session started; the first lap starts now.
  StageTimings(std::string path, std::chrono::steady_clock::time_point wall0);
  /// Ends the current stage as `name` (seconds since the last lap) and writes the file.
  void lap(const std::string& name);
  /// CPU and wall seconds of all sessions so far.
  std::pair<double, double> totals() const;
  const nlohmann::json& wall_seconds() const { return timings_; }  ///< per stage
  const nlohmann::json& cpu_seconds() const { return cpu_timings_; }  ///< per stage

 private:
  std::string path_;
  std::chrono::steady_clock::time_point wall0_;
  nlohmann::json timings_ = nlohmann::json::object(), cpu_timings_ = nlohmann::json::object();
  double earlier_cpu_ = 0, earlier_wall_ = 0;
  std::chrono::steady_clock::time_point t_;  ///< start of the current stage
  double c_ = 0;                             ///< CPU seconds at its start
};

}  // namespace granmix
