// granmix run: the paper's protocol for one mixture, with checkpoints (section 3 of the paper,
// spec.md "Protocol"). Layout of a run directory:
//   .lock                  held (flock) by the process writing the directory
//   config.toml            the resolved configuration (a resumed run must match it); written
//                          when the run starts, removed again if it fails before any work
//   checkpoint/prepared_pv.csv + checkpoint/prepared.h5  p-V rows of the preparation, and the
//                          relaxed state at nu_0 after it
//   checkpoint/unload_nu*.h5 + checkpoint/unloaded.json  captured unloading states, nu_c
//   checkpoint/timings.json  the stage timings so far (a resumed run adds its own)
//   state_nu*.h5 + state_nu*.json  each relaxed state and its finished row
//   beta1_nu*.h5           the relaxed A-only state of each (remove_fines_state)
//   pv.csv                 written with unloaded.json
//   states.csv, run.json   written when the run completes (run.json last)
#include "granmix/run.hpp"

#include <chrono>
#include <ctime>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <optional>
#include <set>
#include <sstream>

#include "granmix/analysis.hpp"
#include "granmix/atomic_file.hpp"
#include "granmix/fire.hpp"
#include "granmix/linear_response.hpp"
#include "granmix/mixture.hpp"
#include "granmix/overlaps.hpp"
#include "granmix/protocol.hpp"
#include "granmix/pv_curve.hpp"
#include "granmix/xdmf.hpp"
#include "granmix/version.hpp"
#include "progress.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace granmix {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string nu_tag(double nu) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(4) << nu;
  return o.str();
}

constexpr const char* kTypeName[3] = {"AA", "AB", "BB"};  // contact_type() order

struct Stages {
  const RunConfig& cfg;
  double tc_aa;          // t_c(AA), s
  SystemOptions sysopt;
  std::vector<Observer*> observers;

  explicit Stages(const RunConfig& c, std::vector<Observer*> obs = {})
      : cfg(c), tc_aa(c.material.contact_duration(c.mixture.r_a, c.mixture.r_a)), observers(std::move(obs)) {
    sysopt.detector = c.protocol.detector;
    sysopt.skin_factor = c.protocol.skin;
  }
  System make_system(const Snapshot& s) const {
    System sys(s, sysopt);
    if (cfg.protocol.mass_scaling != 1.0) sys.scale_mass(kSpeciesB, cfg.protocol.mass_scaling);
    return sys;
  }
  /// Relaxes the system of `d` by protocol.relax_method. The result's force_ratio is the
  /// residual the stopping test used (FIRE: max |F_i| / <|f_c|> over every particle and
  /// contact; damped: over the non-rattlers); `non_rattlers` gets the non-rattler one.
  Driver make_driver(System& sys) const {
    Driver d(sys, sys.default_time_step(cfg.protocol.dt_fraction), cfg.protocol.pv_every_tc * tc_aa);
    for (auto* o : observers) d.add_observer(o);
    return d;
  }
  RelaxCriteria criteria() const {
    RelaxCriteria c;
    c.ke_ratio = cfg.protocol.relax_ke_ratio;
    c.force_tol = cfg.protocol.relax_force_tol;
    c.max_time = cfg.protocol.relax_max_tc * tc_aa;
    c.min_time = 10 * tc_aa;
    c.check_every = tc_aa;
    return c;
  }
  FireOptions fire_options(const Driver& d, double residual_tol) const {
    FireOptions fo;
    fo.residual_tol = residual_tol;
    fo.max_steps = std::int64_t(cfg.protocol.relax_max_tc * tc_aa / d.dt());
    fo.dt0 = 0.0;  // FIRE picks its own step (uniform masses in the minimisation)
    return fo;
  }
  RelaxResult relax(Driver& d, const std::string& stage, double& non_rattlers) const {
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
};

json relax_json(const RelaxResult& r, double tc, double non_rattlers) {
  return {{"converged", r.converged}, {"time_tc", r.time / tc},     {"steps", r.steps},
          {"ke_ratio", r.ke_ratio},   {"force_ratio", r.force_ratio}, {"force_ratio_non_rattlers", non_rattlers},
          {"method", r.method}};
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// CPU seconds of this process so far (all threads).
double process_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

std::size_t count_overlaps(System& sys) {
  std::size_t n = 0;
  for_each_overlap(sys, [&](const Overlap&) { ++n; });
  return n;
}

/// The paper's K: a pure volumetric step nu -> nu (1 + dnu_rel) of the relaxed state, relaxed
/// again; K_t = (2 r_A / k) nu dP_t/dnu from the elastic pressure of each contact type.
json perturbation_modulus(const Stages& st, const Snapshot& relaxed, double dnu_rel, const std::string& tag) {
  const auto t0 = std::chrono::steady_clock::now();
  System sys = st.make_system(relaxed);
  sys.compute_forces();
  const auto p0 = elastic_pressure_by_type(sys);
  const std::size_t c0 = count_overlaps(sys);
  const double nu = sys.volume_fraction();
  const double dnu = dnu_rel * nu;
  const double sc = std::cbrt(nu / (nu + dnu));
  sys.scale_box({sc, sc, sc});
  Driver d = st.make_driver(sys);
  double nr1 = 0;
  const RelaxResult r1 = st.relax(d, "perturb " + tag, nr1);
  const auto p1 = elastic_pressure_by_type(sys);
  const double rA = reference_radius_A(relaxed.radius, relaxed.species);
  const double scale = with_law(sys.contact_law(), [&](const auto& law) { return law.reduced(1.0, rA); }) * nu / dnu;
  json out;
  double sum = 0.0;
  for (int t = 0; t < 3; ++t) {
    const double k = scale * (p1[t] - p0[t]);
    out[std::string("K_perturbation_") + kTypeName[t]] = k;
    sum += k;
  }
  out["K_perturbation"] = sum;
  out["K_contacts_changed"] = double(count_overlaps(sys)) - double(c0);
  out["relax_perturb"] = relax_json(r1, st.tc_aa, nr1);
  out["K_perturbation_ok"] = r1.converged;
  out["K_perturbation_seconds"] = seconds_since(t0);
  return out;
}

/// Linear-response K of the static contact network (docs/equilibrium.md section 4).
json linear_modulus(const Stages& st, const Snapshot& relaxed) {
  const auto t0 = std::chrono::steady_clock::now();
  json out;
  try {
    LinearResponseOptions lo;
    lo.detector = st.cfg.protocol.detector;
    const BulkModulus lk = linear_bulk_modulus(relaxed, lo);
    out["K_linear"] = lk.K;
    for (int t = 0; t < 3; ++t) out[std::string("K_linear_") + kTypeName[t]] = lk.K_part[t];
    out["K_linear_affine"] = lk.K_affine;
    out["K_linear_ok"] = lk.ok;
    if (!lk.ok) out["K_linear_error"] = lk.message;
  } catch (const std::exception& e) {
    out["K_linear_ok"] = false;
    out["K_linear_error"] = e.what();
  }
  out["K_linear_seconds"] = seconds_since(t0);  // network + solve
  return out;
}

/// The bulk modulus columns of a relaxed state (see bulk_modulus_columns in run.hpp).
json modulus_columns(const Stages& st, const Snapshot& relaxed, double dnu_rel, const std::string& tag) {
  const auto& P = st.cfg.protocol;
  json out = json::object();
  auto compute = [&](const std::string& m) {
    if (m == "linear" && !out.contains("K_linear_ok")) out.update(linear_modulus(st, relaxed));
    if (m == "perturbation" && !out.contains("K_perturbation_ok"))
      out.update(perturbation_modulus(st, relaxed, dnu_rel, tag));
  };
  auto ok = [&](const std::string& m) { return out.value("K_" + m + "_ok", false); };
  const std::string other = P.bulk_modulus == "linear" ? "perturbation" : "linear";
  compute(P.bulk_modulus);
  if (P.bulk_modulus_crosscheck) compute(other);
  std::string method = P.bulk_modulus;
  if (!ok(method)) {
    // never a silent failure: K from the other method if that one works, and K_method says so
    compute(other);
    if (ok(other)) {
      std::fprintf(stderr, "granmix: warning: the %s K of %s failed; column K is the %s K\n", method.c_str(),
                   tag.c_str(), other.c_str());
      method = other;
    }
  }
  auto value = [&](const std::string& k) { return out.contains(k) ? out[k] : json(NAN); };
  const std::string src = "K_" + method;
  out["K"] = value(src);
  for (int t = 0; t < 3; ++t) out[std::string("K_") + kTypeName[t]] = value(src + "_" + kTypeName[t]);
  out["K_method"] = method;
  return out;
}

/// Certificate of the relaxed state `s`; with accept_polished, `s` becomes the Newton-polished
/// state when the solve converged without a contact change between non-rattlers, and the
/// eq_* columns are those of the state kept (the polish of the relaxed one: polish_*).
/// Returns whether the certificate asks for a further relaxation; `last` = no further one
/// follows (only then a failure is warned about as final).
bool certify_state(const RunConfig& cfg, const RunOptions::Certifier& certify, Snapshot& s, json& row,
                   const std::string& tag, bool last) {
  const bool accept = cfg.protocol.accept_polished;
  CertifyResult c = certify(s, accept);
  if (accept) {
    auto col = [&](const char* k) { auto it = c.columns.find(k); return it == c.columns.end() ? NAN : it->second; };
    std::string why;
    if (col("eq_converged") != 1.0) why = "the Newton solve did not converge";
    else if (col("eq_contacts_opened") != 0.0 || col("eq_contacts_closed") != 0.0)
      why = "contacts between non-rattlers opened or closed";
    else if (c.polished.size() != s.size()) why = "no polished positions";
    for (const auto& [k, v] : c.columns) row["polish_" + k.substr(3)] = v;  // eq_x -> polish_x
    row["polish_accepted"] = why.empty();
    if (!why.empty()) {
      row["polish_reason"] = why;
      std::fprintf(stderr, "granmix: warning: state %s keeps its relaxed positions: %s\n", tag.c_str(), why.c_str());
    } else {
      s.position = std::move(c.polished);
      s.velocity.assign(s.size(), Vec3{});
      c = certify(s, false);  // the certificate of the state that is kept
    }
  }
  for (const auto& [k, v] : c.columns) row[k] = v;
  const bool failed = row.value("eq_passes", 0.0) != 1.0;
  if (failed && (last || !c.relax_further))
    std::fprintf(stderr, "granmix: warning: state %s failed its equilibrium certificate (see eq_* columns)\n",
                 tag.c_str());
  return failed && c.relax_further;
}

/// Relaxes `start`, certifies it (when `certify` is set), analyses it and measures K; returns
/// the row and the relaxed (or polished) snapshot.
struct StateResult {
  json row;
  Snapshot relaxed;
};

StateResult relax_and_measure(const Stages& st, const Snapshot& start, double dnu_rel, const std::string& tag,
                              const RunOptions::Certifier* certify, int relax_further = 0) {
  System sys = st.make_system(start);
  Driver d = st.make_driver(sys);
  double nr0 = 0;
  const RelaxResult r0 = st.relax(d, "relax " + tag, nr0);
  StateResult out;
  out.relaxed = sys.snapshot();
  json checks = json::object();
  if (certify && *certify) {
    // A state that fails on the residual or the correction is relaxed further by FIRE with a
    // 10x tighter force tolerance each time and certified again (issue 4: "relaxed further or
    // reported as failed"); the row keeps the last certificate and a warning if it still fails.
    int attempts = 1;
    std::int64_t further_steps = 0;
    double tol = st.cfg.protocol.relax_force_tol;
    for (;; ++attempts) {
      checks = json::object();
      const bool last = attempts > relax_further;
      if (!certify_state(st.cfg, *certify, out.relaxed, checks, tag, last) || last) break;
      tol /= 10;
      const FireResult fr = fire_relax(sys, st.fire_options(d, tol));
      further_steps += fr.steps;
      std::fprintf(stderr,
                   "granmix: state %s failed its equilibrium certificate; relaxed further by FIRE to %.0e "
                   "(%lld steps, residual %.2e), certifying again\n",
                   tag.c_str(), tol, static_cast<long long>(fr.steps), fr.residual);
      out.relaxed = sys.snapshot();
    }
    checks["eq_attempts"] = attempts;
    checks["eq_further_steps"] = further_steps;
  }
  json& row = out.row;
  row = to_json_object(analyze_static(out.relaxed, st.cfg.protocol.detector));
  row.update(modulus_columns(st, out.relaxed, dnu_rel, tag));
  row.update(checks);
  row["relax"] = relax_json(r0, st.tc_aa, nr0);
  return out;
}

json flatten(const json& j, const std::string& prefix = "") {
  json out = json::object();
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "_" + it.key();
    if (it->is_object()) {
      const json sub = flatten(*it, key);
      for (auto& [k2, v2] : sub.items()) out[k2] = v2;
    } else if (it->is_array()) {
      continue;  // tensors and per-particle arrays stay in the snapshot/JSON, not the table
    } else {
      out[key] = *it;
    }
  }
  return out;
}

}  // namespace

json bulk_modulus_columns(const RunConfig& cfg, const Snapshot& relaxed) {
  const Stages st(cfg);
  System sys = st.make_system(relaxed);
  return flatten(modulus_columns(st, relaxed, cfg.protocol.dnu / sys.volume_fraction(), "snapshot"));
}

const std::vector<std::string>& state_columns() {
  static const std::vector<std::string> c{"N_B_total", "beta", "size_ratio", "nu", "seed", "C_star", "nu_star",
                                          "Fv", "p_n", "p", "K", "K_AA", "K_AB", "K_BB", "nu_c",
                                          "K_method"};
  return c;
}

namespace {

bool is_number(const json& j, const char* k) {
  auto it = j.find(k);
  return it != j.end() && it->is_number();
}
bool is_number_or_null(const json& j, const char* k) {  // NaN is written as null
  auto it = j.find(k);
  return it != j.end() && (it->is_number() || it->is_null());
}

/// Why `row` (read from state_<tag>.json) cannot be the finished row of state `nu` of this
/// mixture; empty when it can.
std::string state_row_problem(const json& row, double nu, const MixtureConfig& M) {
  if (!row.is_object()) return "not a JSON object";
  for (const char* k : {"nu", "nu_nominal", "N_A_total", "N_B_total", "seed", "C_star", "p", "p_n"})
    if (!is_number(row, k)) return std::string("key ") + k + " is missing or not a number";
  for (const char* k : {"K", "nu_c"})
    if (!is_number_or_null(row, k)) return std::string("key ") + k + " is missing or not a number";
  if (!row.contains("K_method") || !row["K_method"].is_string()) return "key K_method is missing or not a string";
  if (nu_tag(row["nu_nominal"].get<double>()) != nu_tag(nu))
    return "nu_nominal = " + row["nu_nominal"].dump() + " is not the state of its file name (nu = " + nu_tag(nu) + ")";
  if (row["N_A_total"].get<double>() != double(M.n_a) || row["N_B_total"].get<double>() != double(M.n_b))
    return "N_A_total, N_B_total = " + row["N_A_total"].dump() + ", " + row["N_B_total"].dump() +
           " are not this mixture's " + std::to_string(M.n_a) + ", " + std::to_string(M.n_b);
  if (!row["seed"].is_number_integer() || row["seed"].get<std::uint64_t>() != M.seed)
    return "seed = " + row["seed"].dump() + " is not this mixture's " + std::to_string(M.seed);
  return "";
}

std::string unloaded_problem(const json& u) {
  if (!u.is_object()) return "not a JSON object";
  for (const char* k : {"nu_c", "nu_c_fit"})
    if (!is_number_or_null(u, k)) return std::string("key ") + k + " is missing or not a number";
  if (!u.contains("steps") || !u["steps"].is_number_integer()) return "key steps is missing or not an integer";
  if (!is_number(u, "dt") || !(u["dt"].get<double>() > 0)) return "key dt is missing or not a positive number";
  return "";
}

/// A checkpoint JSON file, when it parses and `problem` finds nothing wrong with it. An invalid
/// one is not finished work: it is recomputed (its inputs are on disk, and the computation is
/// deterministic, so the result is that of an uninterrupted run), and the file is moved aside
/// (never deleted) with a warning naming it.
std::optional<json> read_checkpoint_json(const std::string& path, const std::function<std::string(const json&)>& problem) {
  if (!fs::exists(path)) return std::nullopt;
  std::string why;
  json j;
  try {
    j = json::parse(read_text(path));
    why = problem(j);
  } catch (const std::exception& e) {
    why = std::string("not valid JSON: ") + e.what();
  }
  if (why.empty()) return j;
  const std::string aside = move_aside(path, "invalid");
  std::fprintf(stderr, "granmix: warning: %s is not a valid checkpoint (%s); moved to %s, computing it again\n",
               path.c_str(), why.c_str(), aside.c_str());
  return std::nullopt;
}

bool run_json_ok(const std::string& path) {
  try {
    const json j = json::parse(read_text(path));
    return j.is_object() && j.contains("timings_s") && j["timings_s"].is_object();
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

System make_stage_system(const RunConfig& cfg, const Snapshot& s) { return Stages(cfg).make_system(s); }

namespace {

std::vector<json> run_protocol_locked(const RunConfig& cfg, const std::string& outdir, const RunOptions& opt,
                                      std::chrono::steady_clock::time_point wall0) {
  const auto& P = cfg.protocol;
  const auto& M = cfg.mixture;
  const fs::path dir(outdir);
  // what identifies the run: everything but the [sweep] section (runs of different sweeps may
  // share a directory, one per (n_b, seed))
  RunConfig run_cfg = cfg;
  run_cfg.sweep = SweepConfig{};
  const std::string cfg_text = to_toml(run_cfg);
  const std::string cfg_path = (dir / "config.toml").string();
  if (run_has_results(outdir)) {
    const auto diff = stored_config_differences(outdir, run_cfg);
    if (!diff.empty())
      throw std::runtime_error("output directory " + outdir + " holds a run with a different configuration (" +
                               join_differences(diff) + "): use another --out or delete it");
  } else {
    write_file_atomically(cfg_path, cfg_text);  // nothing computed yet: any earlier config.toml is no run
  }
  const fs::path ck = dir / "checkpoint";
  fs::create_directories(ck);
  std::vector<double> nus = P.nu_states;
  std::sort(nus.begin(), nus.end(), std::greater<>());
  auto tag_of = [](double nu) { return "nu" + nu_tag(nu); };
  auto row_path_of = [&](double nu) { return (dir / ("state_" + tag_of(nu) + ".json")).string(); };
  auto unload_path_of = [&](double nu) { return (ck / ("unload_" + tag_of(nu) + ".h5")).string(); };

  // ---- finished states (each one checked), and whether the whole run is finished ----
  std::vector<std::optional<json>> done(nus.size());
  bool all_done = true;
  for (std::size_t i = 0; i < nus.size(); ++i) {
    done[i] = read_checkpoint_json(row_path_of(nus[i]),
                                   [&](const json& j) { return state_row_problem(j, nus[i], M); });
    all_done = all_done && done[i].has_value();
  }
  const std::string unloaded_path = (ck / "unloaded.json").string();
  const std::string run_json_path = (dir / "run.json").string();
  if (all_done && run_is_finished(outdir) && run_json_ok(run_json_path)) {
    std::fprintf(stderr, "granmix: %s holds the finished run of this configuration: nothing to do (its files are "
                 "left as they are)\n", outdir.c_str());
    std::vector<json> rows;
    for (auto& r : done) rows.push_back(*r);
    add_predictions(rows);
    return rows;
  }

  // wall and CPU seconds per stage: on a shared machine the CPU time is the honest cost. An
  // earlier session's timings (up to its last checkpoint) are kept and this one's added.
  json timings = json::object(), cpu_timings = json::object();
  double earlier_cpu = 0, earlier_wall = 0;
  const std::string timings_path = (ck / "timings.json").string();
  if (auto t = read_checkpoint_json(timings_path, [](const json& j) -> std::string {
        if (!j.is_object() || !j.contains("timings_s") || !j["timings_s"].is_object() || !j.contains("cpu_timings_s") ||
            !j["cpu_timings_s"].is_object() || !is_number(j, "cpu_s") || !is_number(j, "wall_s"))
          return "needs objects timings_s, cpu_timings_s and numbers cpu_s, wall_s";
        return "";
      })) {
    timings = (*t)["timings_s"];
    cpu_timings = (*t)["cpu_timings_s"];
    earlier_cpu = (*t)["cpu_s"].get<double>();
    earlier_wall = (*t)["wall_s"].get<double>();
  }
  auto totals = [&] {
    return std::make_pair(earlier_cpu + process_cpu_s(), earlier_wall + seconds_since(wall0));
  };
  auto lap = [&, t = std::chrono::steady_clock::now(), c = process_cpu_s()](const std::string& name) mutable {
    const auto now = std::chrono::steady_clock::now();
    const double cnow = process_cpu_s();
    timings[name] = std::chrono::duration<double>(now - t).count();
    cpu_timings[name] = cnow - c;
    t = now;
    c = cnow;
    const auto [cpu, wall] = totals();
    write_file_atomically(timings_path, json{{"timings_s", timings}, {"cpu_timings_s", cpu_timings}, {"cpu_s", cpu},
                                             {"wall_s", wall}}.dump(1));
  };

  ProgressLine progress(opt.label.empty() ? "[n_b=" + std::to_string(M.n_b) + "]" : opt.label, opt.progress);
  PVRecorder pv;
  pv.r_a = M.r_a;
  Stages st(cfg, {&progress, &pv});
  json unloaded;
  if (fs::exists(unloaded_path) || !all_done) {
    std::optional<json> u = read_checkpoint_json(unloaded_path, unloaded_problem);
    for (std::size_t i = 0; u && i < nus.size(); ++i)
      if (!done[i] && !fs::exists(unload_path_of(nus[i]))) {
        std::fprintf(stderr, "granmix: warning: %s is missing: loading and unloading again\n",
                     unload_path_of(nus[i]).c_str());
        u.reset();
      }
    if (u) unloaded = *u;
  }
  if (unloaded.is_null() && !all_done) {
    // ---- preparation: randomize, compress to nu_0, relax ----
    Snapshot prepared;
    const std::string prep_path = (ck / "prepared.h5").string();
    const std::string prep_pv_path = (ck / "prepared_pv.csv").string();
    std::string prep_pv_lines;  // the p-V rows of the preparation
    if (fs::exists(prep_path)) {
      prepared = read_snapshot(prep_path);
      const std::string text = fs::exists(prep_pv_path) ? read_text(prep_pv_path) : "";
      if (text.rfind(PVRecorder::header(), 0) == 0) prep_pv_lines = text.substr(std::string(PVRecorder::header()).size());
      else
        std::fprintf(stderr, "granmix: warning: %s is missing or has no pv.csv header: pv.csv will lack the rows of "
                     "the preparation\n", prep_pv_path.c_str());
    } else {
      const double speed = P.gas_speed > 0 ? P.gas_speed : 2.0 * M.r_a / (100.0 * st.tc_aa);
      System sys = st.make_system(make_random_gas(M, cfg.material, P.nu_init, speed));
      Driver d = st.make_driver(sys);
      d.run(P.randomize_tc * st.tc_aa, "randomize");
      d.deform_to(P.nu_0, P.prep_rate_tc / st.tc_aa, "prepare");
      d.run(P.relax_prep_tc * st.tc_aa, "relax nu_0");
      prepared = sys.snapshot();
      prepared.stage = "prepared";
      prep_pv_lines = pv.rows_csv();
      pv.rows.clear();
      // the p-V rows first: prepared.h5 is what marks the stage as done
      write_file_atomically(prep_pv_path, PVRecorder::header() + prep_pv_lines);
      write_snapshot(prep_path, prepared);
      lap("prepare_s");
      test_hook_after_write(prep_path);
    }
    // ---- load to nu_max, unload to nu_0, capturing the states on the way down ----
    System sys = st.make_system(prepared);
    Driver d = st.make_driver(sys);
    const double rate = P.strain_rate_tc / st.tc_aa;
    d.deform_to(P.nu_max, rate, "load");
    for (double nu : nus) {
      d.deform_to(nu, rate, "unload");
      Snapshot s = sys.snapshot();
      s.stage = "unload";
      write_snapshot(unload_path_of(nu), s);
      test_hook_after_write(unload_path_of(nu));
    }
    d.deform_to(P.nu_0, rate, "unload");
    // a small or fine-rich packing can jam below nu_0: keep unloading until p_n vanishes
    const double p_exp = with_law(sys.contact_law(), [](const auto& l) { return l.pressure_exponent; });
    auto jam = jamming_point(pv.rows, kJammingThreshold, p_exp);
    double nu_end = P.nu_0;
    for (double nu = P.nu_0 - 0.005; std::isnan(jam.nu_c) && nu > 0.5; nu -= 0.005) {
      d.deform_to(nu, rate, "unload");
      nu_end = nu;
      jam = jamming_point(pv.rows, kJammingThreshold, p_exp);
    }
    lap("load_unload_s");
    unloaded = {{"nu_c", jam.nu_c}, {"nu_c_fit", jam.nu_c_fit}, {"steps", d.steps()}, {"dt", d.dt()}};
    if (!jam.note.empty()) {
      // the states are still valid (nu_c is read off the p-V curve, nothing else depends on
      // it), so the run goes on; the rows and run.json say why nu_c is missing
      unloaded["nu_c_note"] = jam.note + " (unloaded to nu = " + std::to_string(nu_end) + ")";
      std::fprintf(stderr, "granmix: warning: %s: nu_c is NaN: %s; the states and K are not affected, the "
                   "predictions that need nu_c are NaN (column nu_c_note)\n", outdir.c_str(),
                   unloaded["nu_c_note"].get<std::string>().c_str());
    }
    write_file_atomically((dir / "pv.csv").string(), PVRecorder::header() + prep_pv_lines + pv.rows_csv());
    write_file_atomically(unloaded_path, unloaded.dump(1));
    test_hook_after_write(unloaded_path);
  }
  pv.rows.clear();
  st.observers = {&progress};  // relaxations are not part of the p-V curve
  // ---- every captured state: relax, analyse, perturb for K, and the beta -> 1 limit ----
  std::vector<json> rows;
  for (std::size_t i = 0; i < nus.size(); ++i) {
    const double nu = nus[i];
    const std::string tag = tag_of(nu);
    const std::string row_path = row_path_of(nu);
    if (done[i]) {
      rows.push_back(*done[i]);
      continue;
    }
    const Snapshot captured = read_snapshot(unload_path_of(nu));
    StateResult res = relax_and_measure(st, captured, P.dnu / nu, tag, &opt.certify, opt.relax_further);
    json row = flatten(res.row);
    if (P.remove_fines_state) {
      // the beta -> 1 limit: every B removed from the relaxed packing, relaxed again (not
      // certified); the A-only packing sits closer to jamming (nu / (1 + phi))
      Snapshot a_only;
      a_only.box = res.relaxed.box;
      a_only.material = res.relaxed.material;
      for (std::size_t k = 0; k < res.relaxed.size(); ++k)
        if (res.relaxed.species[k] == kSpeciesA) {
          a_only.position.push_back(res.relaxed.position[k]);
          a_only.radius.push_back(res.relaxed.radius[k]);
          a_only.species.push_back(kSpeciesA);
          a_only.velocity.push_back(res.relaxed.velocity.empty() ? Vec3{} : res.relaxed.velocity[k]);
        }
      StateResult lim_res = relax_and_measure(st, a_only, P.dnu / nu, tag + " A only", nullptr);
      const json lim = flatten(lim_res.row);
      row["K_beta1"] = lim["K"];
      row["K_beta1_method"] = lim["K_method"];
      if (lim.contains("K_linear_ok")) row["K_beta1_linear"] = lim["K_linear_ok"] == true ? lim["K_linear"] : json(NAN);
      if (lim.contains("K_perturbation")) row["K_beta1_perturbation"] = lim["K_perturbation"];
      row["nu_beta1"] = lim["nu"];
      row["C_star_beta1"] = lim["C_star"];
      row["p_beta1"] = lim["p"];
      lim_res.relaxed.stage = "relaxed A only";
      write_snapshot((dir / ("beta1_" + tag + ".h5")).string(), lim_res.relaxed);
    }
    row["N_B_total"] = M.n_b;
    row["N_A_total"] = M.n_a;
    row["beta"] = M.beta();
    row["size_ratio"] = M.size_ratio();
    row["seed"] = M.seed;
    row["nu_nominal"] = nu;
    row["nu_c"] = unloaded["nu_c"];
    row["nu_c_fit"] = unloaded["nu_c_fit"];
    if (unloaded.contains("nu_c_note")) row["nu_c_note"] = unloaded["nu_c_note"];
    Snapshot out = res.relaxed;
    out.stage = "relaxed";
    for (auto& [k, v] : row.items())
      if (v.is_number()) out.attributes[k] = v.get<double>();
      else if (v.is_boolean()) out.attributes[k] = v.get<bool>() ? 1.0 : 0.0;
    const std::string snap_path = (dir / ("state_" + tag + ".h5")).string();
    write_snapshot(snap_path, out);
    write_xdmf(snap_path, out);  // so ParaView opens the snapshot
    write_file_atomically(row_path, row.dump(1));
    rows.push_back(row);
    lap("state_" + tag + "_s");
    test_hook_after_write(row_path);
  }
  progress.finish();
  add_predictions(rows);
  const std::string states_path = (dir / "states.csv").string();
  write_rows_csv(states_path, rows, state_columns());
  test_hook_after_write(states_path);
  const auto [cpu_s, wall_s] = totals();
  json info{{"version", version()},
            {"config", cfg_text},
            {"seed", M.seed},
            {"t_c_AA", st.tc_aa},
            {"unloading", unloaded},
            {"timings_s", timings},
            {"cpu_timings_s", cpu_timings},
            {"cpu_s", cpu_s},
            {"wall_s", wall_s}};
  write_file_atomically(run_json_path, info.dump(1));
  return rows;
}

}  // namespace

std::vector<json> run_protocol(const RunConfig& cfg, const std::string& outdir, const RunOptions& opt) {
  const auto wall0 = std::chrono::steady_clock::now();
  const auto& P = cfg.protocol;
  // refused before anything is written
  if (P.accept_polished && !opt.certify)
    throw std::runtime_error("protocol.accept_polished = true needs the KINSOL equilibrium certificate, and this "
                             "granmix was built without SUNDIALS (GRANMIX_WITH_SUNDIALS=OFF)");
  const fs::path dir(outdir);
  const bool existed = fs::exists(dir);
  fs::create_directories(dir);
  // a start that fails before any work leaves nothing behind: no config.toml that would block
  // the next start, and no directory if this call made it
  auto undo_failed_start = [&] {
    std::error_code ec;
    if (run_has_results(outdir)) return;
    fs::remove(dir / "config.toml", ec);
    fs::remove(dir / "checkpoint", ec);  // only when empty
    if (!existed) {
      fs::remove(dir / ".lock", ec);
      fs::remove(dir, ec);  // only when empty
    }
  };
  std::optional<DirLock> lock;
  try {
    lock.emplace(outdir);
  } catch (...) {
    if (!existed) { std::error_code ec; fs::remove(dir, ec); }
    throw;
  }
  try {
    return run_protocol_locked(cfg, outdir, opt, wall0);
  } catch (...) {
    undo_failed_start();
    throw;
  }
}

void write_rows_csv(const std::string& path, const std::vector<json>& rows, const std::vector<std::string>& first) {
  std::vector<std::string> cols = first;
  std::set<std::string> have(first.begin(), first.end());
  std::set<std::string> rest;
  for (const auto& r : rows)
    for (auto& [k, v] : r.items())
      if (!have.count(k) && !v.is_object() && !v.is_array()) rest.insert(k);
  cols.insert(cols.end(), rest.begin(), rest.end());
  std::ostringstream o;
  o.precision(12);
  for (std::size_t c = 0; c < cols.size(); ++c) o << (c ? "," : "") << cols[c];
  o << '\n';
  for (const auto& r : rows) {
    for (std::size_t c = 0; c < cols.size(); ++c) {
      if (c) o << ',';
      auto it = r.find(cols[c]);
      if (it == r.end() || it->is_null()) continue;
      if (it->is_number()) o << it->get<double>();
      else if (it->is_boolean()) o << (it->get<bool>() ? 1 : 0);
      else if (it->is_string()) {
        std::string s = it->get<std::string>();
        for (auto& ch : s) if (ch == ',' || ch == '\n') ch = ';';
        o << s;
      }
    }
    o << '\n';
  }
  write_file_atomically(path, o.str());
}

std::vector<json> read_rows_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> cols;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cols.push_back(c);
  }
  std::vector<json> rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    json r = json::object();
    std::size_t c = 0, pos = 0;
    while (c < cols.size()) {
      const std::size_t e = line.find(',', pos);
      const std::string v = line.substr(pos, e == std::string::npos ? std::string::npos : e - pos);
      if (!v.empty()) {
        char* end = nullptr;
        const double d = std::strtod(v.c_str(), &end);
        if (end && *end == '\0') r[cols[c]] = d;
        else r[cols[c]] = v;
      }
      ++c;
      if (e == std::string::npos) break;
      pos = e + 1;
    }
    rows.push_back(r);
  }
  return rows;
}

}  // namespace granmix
