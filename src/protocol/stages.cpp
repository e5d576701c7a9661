// The settings shared by a run's stages, their relaxation, and the stage timings.
#include "stages.hpp"

#include <ctime>

#include "granmix/atomic_file.hpp"
#include "granmix/run.hpp"
#include "run_dir.hpp"

using nlohmann::json;

namespace granmix {

Stages::Stages(const RunConfig& c, std::vector<Observer*> obs)
    : cfg(c), tc_aa(c.material.contact_duration(c.mixture.r_a, c.mixture.r_a)), observers(std::move(obs)) {
  sysopt.detector = c.protocol.detector;
  sysopt.skin_factor = c.protocol.skin;
}

System Stages::make_system(const Snapshot& s) const {
  System sys(s, sysopt);
  if (cfg.protocol.mass_scaling != 1.0) sys.scale_mass(kSpeciesB, cfg.protocol.mass_scaling);
  return sys;
}

Driver Stages::make_driver(System& sys) const {
  Driver d(sys, sys.default_time_step(cfg.protocol.dt_fraction), cfg.protocol.pv_every_tc * tc_aa);
  for (auto* o : observers) d.add_observer(o);
  return d;
}

RelaxCriteria Stages::criteria() const {
  RelaxCriteria c;
  c.ke_ratio = cfg.protocol.relax_ke_ratio;
  c.force_tol = cfg.protocol.relax_force_tol;
  c.max_time = cfg.protocol.relax_max_tc * tc_aa;
  c.min_time = 10 * tc_aa;
  c.check_every = tc_aa;
  return c;
}

FireOptions Stages::fire_options(const Driver& d, double residual_tol) const {
  FireOptions fo;
  fo.residual_tol = residual_tol;
  fo.max_steps = std::int64_t(cfg.protocol.relax_max_tc * tc_aa / d.dt());
  fo.dt0 = 0.0;  // FIRE picks its own step (uniform masses in the minimisation)
  return fo;
}

RelaxResult Stages::relax(Driver& d, const std::string& stage, double& non_rattlers) const {
  if (cfg.protocol.relax_method == "damped") {
    RelaxResult r = d.relax_damped(criteria(), stage);
    non_rattlers = r.force_ratio;
    return r;
  }
  // FIRE minimises the elastic energy at fixed box (docs/equilibrium.md)
  System& sys = d.system();
  const FireResult fr = fire_relax(sys, fire_options(d, cfg.protocol.relax_force_tol));
  RelaxResult r;
  r.method = "fire";
  r.converged = fr.converged;
  r.steps = fr.steps;
  r.time = double(fr.steps) * d.dt();
  r.ke_ratio = 0.0;
  r.force_ratio = fr.residual;
  non_rattlers = static_residual(sys).max_force_ratio;
  return r;
}

System make_stage_system(const RunConfig& cfg, const Snapshot& s) { return Stages(cfg).make_system(s); }

json relax_json(const RelaxResult& r, double tc, double non_rattlers) {
  return {{"converged", r.converged}, {"time_tc", r.time / tc},     {"steps", r.steps},
          {"ke_ratio", r.ke_ratio},   {"force_ratio", r.force_ratio}, {"force_ratio_non_rattlers", non_rattlers},
          {"method", r.method}};
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

namespace {

// CPU seconds of this process so far (all threads).
double process_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

}  // namespace

StageTimings::StageTimings(std::string path, std::chrono::steady_clock::time_point wall0)
    : path_(std::move(path)), wall0_(wall0) {
  if (auto t = read_checkpoint_json(path_, [](const json& j) -> std::string {
        if (!j.is_object() || !j.contains("timings_s") || !j["timings_s"].is_object() || !j.contains("cpu_timings_s") ||
            !j["cpu_timings_s"].is_object() || !is_number(j, "cpu_s") || !is_number(j, "wall_s"))
          return "needs objects timings_s, cpu_timings_s and numbers cpu_s, wall_s";
        return "";
      })) {
    timings_ = (*t)["timings_s"];
    cpu_timings_ = (*t)["cpu_timings_s"];
    earlier_cpu_ = (*t)["cpu_s"].get<double>();
    earlier_wall_ = (*t)["wall_s"].get<double>();
  }
  t_ = std::chrono::steady_clock::now();
  c_ = process_cpu_s();
}

std::pair<double, double> StageTimings::totals() const {
  return std::make_pair(earlier_cpu_ + process_cpu_s(), earlier_wall_ + seconds_since(wall0_));
}

void StageTimings::lap(const std::string& name) {
  const auto now = std::chrono::steady_clock::now();
  const double cnow = process_cpu_s();
  timings_[name] = std::chrono::duration<double>(now - t_).count();
  cpu_timings_[name] = cnow - c_;
  t_ = now;
  c_ = cnow;
  const auto [cpu, wall] = totals();
  write_file_atomically(path_, json{{"timings_s", timings_}, {"cpu_timings_s", cpu_timings_}, {"cpu_s", cpu},
                                    {"wall_s", wall}}.dump(1));
}

}  // namespace granmix
