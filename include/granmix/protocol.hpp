// Protocol stages (paper section 3): small units that move a System
// through randomisation, isotropic compression/unloading at a strain rate and relaxation.
// A stage never writes files: observers and the runner (run.hpp) do.
#pragma once
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "granmix/integrator.hpp"
#include "granmix/system.hpp"

namespace granmix {

/// Thrown when the dynamics becomes unstable (non-finite energy, overlaps beyond a fraction
/// of the radius). `last_good` is the last state that passed the checks.
class InstabilityError : public std::runtime_error {
 public:
  InstabilityError(const std::string& what, double suggested_dt, Snapshot last_good)
      : std::runtime_error(what), suggested_dt(suggested_dt), last_good(std::move(last_good)) {}
  double suggested_dt;
  Snapshot last_good;
};

/// Sees the system at regular sampling intervals (p-V curve, progress line).
class Observer {
 public:
  virtual ~Observer() = default;
  /// `fraction` = progress of the current stage in [0, 1] (or < 0 when unknown).
  virtual void sample(const System& sys, const std::string& stage, double fraction) = 0;
};

/// Net elastic force balance of a state: over the non-rattlers (>= 4 contacts, iteratively),
/// max |F_i| / <|f_c|> with f_c the elastic contact forces k delta. A frictional system: over
/// the particles with >= 2 contacts, max(|F_i|, |T_i| / r_i) / <|f_c|> with F_i, T_i the force
/// and torque of its last evaluation (normal and tangential contact forces).
struct StaticResidual {
  double max_force_ratio = 0.0;
  double mean_contact_force = 0.0;  ///< N
  std::size_t non_rattlers = 0;
  std::size_t contacts = 0;
};
StaticResidual static_residual(System& sys);

/// Elastic pressure (Pa) by contact type AA, AB, BB: (1/3V) sum_c k delta_c l_c.
std::array<double, 3> elastic_pressure_by_type(System& sys);

struct RelaxCriteria {
  double ke_ratio = 1e-9;     ///< E_kin / E_pot
  double force_tol = 1e-4;    ///< max |F_i| / <|f_c|>
  double max_time = 0.0;      ///< s; give up
  double min_time = 0.0;      ///< s; never stop before
  double check_every = 0.0;   ///< s
};
struct RelaxResult {
  bool converged = false;
  double time = 0.0;          ///< s spent
  std::int64_t steps = 0;
  double ke_ratio = 0.0;
  double force_ratio = 0.0;
  std::string method;
};

/// Drives a System with a stepper and a fixed time step; checks stability at every sample.
class Driver {
 public:
  Driver(System& sys, double dt, double sample_every, std::unique_ptr<Stepper> stepper = nullptr);
  System& system() { return sys_; }
  double dt() const { return dt_; }
  void add_observer(Observer* o) { observers_.push_back(o); }

  /// Constant-volume dynamics for `duration` (s).
  void run(double duration, const std::string& stage);
  /// Isotropic deformation at volumetric true strain rate magnitude rate_v (1/s) until the
  /// volume fraction equals nu_target exactly (the last step is shortened in strain).
  void deform_to(double nu_target, double rate_v, const std::string& stage);
  /// Deformation at the constant diagonal true strain rate `rate` (1/s) for round(duration /
  /// dt) steps; the rate is zero again on return.
  void strain(const Vec3& rate, double duration, const std::string& stage);
  /// Damped dynamics at constant volume until the criteria hold or max_time passes.
  RelaxResult relax_damped(const RelaxCriteria& c, const std::string& stage);

  std::int64_t steps() const { return steps_; }

 private:
  /// One step; `more`: the caller steps again right away without looking at the state, so the
  /// stepper may leave its last half kick pending (never on a sampling step).
  void advance(const std::string& stage, double fraction, bool more);
  void check_and_sample(const std::string& stage, double fraction);
  System& sys_;
  double dt_;
  double sample_every_;
  std::unique_ptr<Stepper> stepper_;
  std::vector<Observer*> observers_;
  std::int64_t steps_ = 0;
  double next_sample_ = 0.0;
  Snapshot last_good_;
};

}  // namespace granmix
