// granmix run: the paper's protocol for one mixture, with checkpoints (section 3 of the paper,
// docs/user-guide.md): prepare a relaxed packing at nu_0, load it to nu_max, unload it to
// nu_c capturing the states on the way down, then relax each captured state, measure it
// (static analysis, bulk modulus, equilibrium certificate) and write its row. The files of a
// run directory are listed in run_dir.hpp; the stages' settings are in stages.hpp, the bulk
// modulus in bulk_modulus.cpp, the certificate policy in certify_policy.cpp and the tables in
// states_table.cpp.
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>

#include "granmix/analysis.hpp"
#include "granmix/atomic_file.hpp"
#include "granmix/mixture.hpp"
#include "granmix/number_text.hpp"
#include "granmix/protocol.hpp"
#include "granmix/pv_curve.hpp"
#include "granmix/version.hpp"
#include "granmix/xdmf.hpp"
#include "bulk_modulus.hpp"
#include "elastic.hpp"
#include "certify_policy.hpp"
#include "progress.hpp"
#include "run_dir.hpp"
#include "stages.hpp"
#include "states_table.hpp"
#include "trajectory_recorder.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace granmix {
namespace {

/// The configuration text that identifies the run in `outdir`: everything but the [sweep]
/// section (runs of different sweeps may share a directory, one per (n_b, seed)). A directory
/// with results of another configuration is refused; one without results gets config.toml.
std::string claim_run_config(const RunConfig& cfg, const std::string& outdir, const RunPaths& paths) {
  RunConfig run_cfg = cfg;
  run_cfg.sweep = SweepConfig{};
  const std::string cfg_text = to_toml(run_cfg);
  if (run_has_results(outdir)) {
    const auto diff = stored_config_differences(outdir, run_cfg);
    if (!diff.empty())
      throw std::runtime_error("output directory " + outdir + " holds a run with a different configuration (" +
                               join_differences(diff) + "): use another --out or delete it");
  } else {
    write_file_atomically(paths.config(), cfg_text);  // nothing computed yet: any earlier config.toml is no run
  }
  return cfg_text;
}

/// The record of the unloading (checkpoint/unloaded.json) when it is valid and every state
/// still to do has its captured snapshot; null otherwise (load and unload again).
json read_unloaded(const RunPaths& paths, const std::vector<double>& nus,
                   const std::vector<std::optional<json>>& done) {
  std::optional<json> u = read_checkpoint_json(paths.unloaded(), unloaded_problem);
  for (std::size_t i = 0; u && i < nus.size(); ++i)
    if (!done[i] && !fs::exists(paths.unload_snapshot(nus[i]))) {
      std::fprintf(stderr, "granmix: warning: %s is missing: loading and unloading again\n",
                   paths.unload_snapshot(nus[i]).c_str());
      u.reset();
    }
  return u ? *u : json();
}

/// The relaxed packing at nu_0 and the p-V rows (CSV, no header) that led to it.
struct Prepared {
  Snapshot state;
  std::string pv_lines;
};

/// Preparation: randomize a gas at nu_init, compress it to nu_0, relax; or read it back from
/// its checkpoint.
Prepared prepare(const Stages& st, const RunPaths& paths, PVRecorder& pv, StageTimings& timings,
                 const std::function<void()>& written) {
  const auto& P = st.cfg.protocol;
  const auto& M = st.cfg.mixture;
  Prepared prep;
  const std::string prep_path = paths.prepared();
  const std::string prep_pv_path = paths.prepared_pv();
  if (fs::exists(prep_path)) {
    prep.state = read_snapshot(prep_path);
    const std::string text = fs::exists(prep_pv_path) ? read_text(prep_pv_path) : "";
    if (text.rfind(PVRecorder::header(), 0) == 0) prep.pv_lines = text.substr(std::string(PVRecorder::header()).size());
    else
      std::fprintf(stderr, "granmix: warning: %s is missing or has no pv.csv header: pv.csv will lack the rows of "
                   "the preparation\n", prep_pv_path.c_str());
    return prep;
  }
  const double speed = P.gas_speed > 0 ? P.gas_speed : 2.0 * M.r_a / (100.0 * st.tc_aa);
  System sys = st.make_system(make_random_gas(M, st.cfg.material, P.nu_init, speed));
  Driver d = st.make_driver(sys);
  d.run(P.randomize_tc * st.tc_aa, "randomize");
  d.deform_to(P.nu_0, P.prep_rate_tc / st.tc_aa, "prepare");
  d.run(P.relax_prep_tc * st.tc_aa, "relax nu_0");
  prep.state = sys.snapshot();
  prep.state.stage = "prepared";
  prep.pv_lines = pv.rows_csv();
  pv.rows.clear();
  // the p-V rows first: prepared.h5 is what marks the stage as done
  write_file_atomically(prep_pv_path, PVRecorder::header() + prep.pv_lines);
  write_snapshot(prep_path, prep.state);
  timings.lap("prepare_s");
  written();
  test_hook_after_write(prep_path);
  return prep;
}

/// Loading to nu_max, then unloading to nu_0 capturing the states `nus` (descending) on the
/// way down, and on until p_n vanishes; nu_c is read off the p-V curve of the unloading.
/// Returns the record of checkpoint/unloaded.json (nu_c, nu_c_fit, steps, dt, nu_c_note).
json load_and_unload(const Stages& st, const Snapshot& prepared, const std::vector<double>& nus,
                     const RunPaths& paths, PVRecorder& pv, StageTimings& timings) {
  const auto& P = st.cfg.protocol;
  System sys = st.make_system(prepared);
  Driver d = st.make_driver(sys);
  const double rate = P.strain_rate_tc / st.tc_aa;
  d.deform_to(P.nu_max, rate, "load");
  for (double nu : nus) {
    d.deform_to(nu, rate, "unload");
    Snapshot s = sys.snapshot();
    s.stage = "unload";
    write_snapshot(paths.unload_snapshot(nu), s);
    test_hook_after_write(paths.unload_snapshot(nu));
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
  timings.lap("load_unload_s");
  json unloaded = {{"nu_c", jam.nu_c}, {"nu_c_fit", jam.nu_c_fit}, {"steps", d.steps()}, {"dt", d.dt()}};
  if (!jam.note.empty()) {
    // the states are still valid (nu_c is read off the p-V curve, nothing else depends on
    // it), so the run goes on; the rows and run.json say why nu_c is missing
    unloaded["nu_c_note"] = jam.note + " (unloaded to nu = " + gtext(nu_end) + ")";
    std::fprintf(stderr, "granmix: warning: %s: nu_c is NaN: %s; the states and K are not affected, the "
                 "predictions that need nu_c are NaN (column nu_c_note)\n", paths.dir.string().c_str(),
                 unloaded["nu_c_note"].get<std::string>().c_str());
  }
  return unloaded;
}

/// A relaxed state's nested row and its relaxed (or polished) snapshot.
struct StateResult {
  json row;
  Snapshot relaxed;
};

/// Relaxes `start`, certifies it (when `certify` is set), analyses it and measures K; returns
/// the row and the relaxed (or polished) snapshot.
StateResult relax_and_measure(const Stages& st, const Snapshot& start, double dnu_rel, const std::string& tag,
                              const RunOptions::Certifier* certify, int relax_further = 0) {
  System sys = st.make_system(start);
  Driver d = st.make_driver(sys);
  double nr0 = 0;
  const RelaxResult r0 = st.relax(d, "relax " + tag, nr0);
  StateResult out;
  out.relaxed = sys.snapshot();
  json checks = json::object();
  if (certify && *certify) checks = certify_relaxed(st, *certify, sys, d, out.relaxed, tag, relax_further);
  json& row = out.row;
  row = to_json_object(analyze_static(out.relaxed, st.cfg.protocol.detector));
  row.update(modulus_columns(st, out.relaxed, dnu_rel, tag));
  row.update(checks);
  row["relax"] = relax_json(r0, st.tc_aa, nr0);
  return out;
}

/// The beta -> 1 limit of a relaxed state: every B removed from the packing, relaxed again
/// (not certified) and measured; the A-only packing sits closer to jamming (nu / (1 + phi)).
/// Adds its columns (K_beta1*, nu_beta1, C_star_beta1, p_beta1) to `row` and writes its
/// snapshot to beta1_<tag>.h5.
void add_beta1_limit(const Stages& st, const Snapshot& relaxed, double nu, const RunPaths& paths, json& row) {
  Snapshot a_only;
  a_only.box = relaxed.box;
  a_only.material = relaxed.material;
  for (std::size_t k = 0; k < relaxed.size(); ++k)
    if (relaxed.species[k] == kSpeciesA) {
      a_only.position.push_back(relaxed.position[k]);
      a_only.radius.push_back(relaxed.radius[k]);
      a_only.species.push_back(kSpeciesA);
      a_only.velocity.push_back(relaxed.velocity.empty() ? Vec3{} : relaxed.velocity[k]);
    }
  StateResult lim_res = relax_and_measure(st, a_only, st.cfg.protocol.dnu / nu, RunPaths::tag(nu) + " A only", nullptr);
  const json lim = flatten(lim_res.row);
  row["K_beta1"] = lim["K"];
  row["K_beta1_method"] = lim["K_method"];
  if (lim.contains("K_linear_ok")) row["K_beta1_linear"] = lim["K_linear_ok"] == true ? lim["K_linear"] : json(NAN);
  if (lim.contains("K_perturbation")) row["K_beta1_perturbation"] = lim["K_perturbation"];
  row["nu_beta1"] = lim["nu"];
  row["C_star_beta1"] = lim["C_star"];
  row["p_beta1"] = lim["p"];
  lim_res.relaxed.stage = "relaxed A only";
  write_snapshot(paths.beta1_snapshot(nu), lim_res.relaxed);
}

/// The columns that say which mixture and state a row is, and the unloading's nu_c.
void add_mixture_columns(const MixtureConfig& M, double nu, const json& unloaded, json& row) {
  row["N_B_total"] = M.n_b;
  row["N_A_total"] = M.n_a;
  row["beta"] = M.beta();
  row["size_ratio"] = M.size_ratio();
  row["seed"] = M.seed;
  // ---- mixture by (delta, X_S): the actual X_S, and the targets when given ----
  row["x_s"] = M.x_s();
  if (!std::isnan(M.given_size_ratio)) row["size_ratio_given"] = M.given_size_ratio;
  if (!std::isnan(M.given_x_s)) row["x_s_given"] = M.given_x_s;
  // ---- end ----
  row["nu_nominal"] = nu;
  row["nu_c"] = unloaded["nu_c"];
  row["nu_c_fit"] = unloaded["nu_c_fit"];
  if (unloaded.contains("nu_c_note")) row["nu_c_note"] = unloaded["nu_c_note"];
}

// ---- mixture by (delta, X_S) ----
/// The mixture as run: N_A, N_B, phi, the actual r_B/r_A and X_S, and the targets given
/// (mixture.size_ratio, mixture.x_s; null when not given).
json mixture_json(const MixtureConfig& M) {
  auto given = [](double x) { return std::isnan(x) ? json(nullptr) : json(x); };
  return {{"n_a", M.n_a}, {"n_b", M.n_b}, {"phi", M.phi}, {"size_ratio", M.size_ratio()}, {"x_s", M.x_s()},
          {"size_ratio_given", given(M.given_size_ratio)}, {"x_s_given", given(M.given_x_s)}};
}
/// "n_b = 53 from mixture.size_ratio = 0.25 (actual r_B/r_A = 0.2502), X_S = 0.1": what a
/// mixture given by (delta, X_S) became after the rounding of n_b; empty when neither is given.
std::string derived_mixture_text(const MixtureConfig& M) {
  if (std::isnan(M.given_size_ratio) && std::isnan(M.given_x_s)) return "";
  char buf[256];
  std::snprintf(buf, sizeof buf, "n_a = %d, n_b = %d, phi = %.6g: r_B/r_A = %.6g%s, X_S = %.6g%s", M.n_a, M.n_b, M.phi,
                M.size_ratio(), std::isnan(M.given_size_ratio) ? "" : (" (mixture.size_ratio = " + gtext(M.given_size_ratio) + ")").c_str(),
                M.x_s(), std::isnan(M.given_x_s) ? "" : (" (mixture.x_s = " + gtext(M.given_x_s) + ")").c_str());
  return buf;
}
// ---- end mixture by (delta, X_S) ----

/// Writes the finished state: its snapshot (the row's numbers and flags as attributes), the
/// XDMF beside it so that ParaView opens it, and last its row (state_<tag>.json).
void write_state(const RunPaths& paths, double nu, const Snapshot& relaxed, const json& row) {
  Snapshot out = relaxed;
  out.stage = "relaxed";
  for (auto& [k, v] : row.items())
    if (v.is_number()) out.attributes[k] = v.get<double>();
    else if (v.is_boolean()) out.attributes[k] = v.get<bool>() ? 1.0 : 0.0;
  const std::string snap_path = paths.state_snapshot(nu);
  write_snapshot(snap_path, out);
  write_xdmf(snap_path, out);  // so ParaView opens the snapshot
  write_file_atomically(paths.state_row(nu), row.dump(1));
}

/// What the run directory keeps for a resume, as the interruption message says it.
std::string kept_text(const RunPaths& paths, const std::vector<double>& nus) {
  std::string s;
  auto add = [&](const std::string& x) { s += (s.empty() ? "" : ", ") + x; };
  if (fs::exists(paths.prepared())) add("the prepared state (checkpoint/prepared.h5)");
  if (fs::exists(paths.unloaded())) add("the unloading and its captured states (checkpoint/unloaded.json)");
  std::size_t n = 0;
  for (double nu : nus) n += fs::exists(paths.state_row(nu));
  if (n) add(std::to_string(n) + " of " + std::to_string(nus.size()) + " states (state_nu*.json)");
  return s.empty() ? "nothing computed yet" : s;
}

/// The simulated seconds of the dynamics a run still has to do: the preparation (unless
/// `prepared`) and the loading and unloading to nu_0 (the unloading on below nu_0 is not known
/// in advance). Volumetric true strain rate: the time from nu_1 to nu_2 is |ln(nu_2/nu_1)| / rate.
double dynamics_seconds(const ProtocolConfig& P, double tc, bool prepared) {
  double t = 2.0 * std::log(P.nu_max / P.nu_0) / (P.strain_rate_tc / tc);
  if (!prepared)
    t += (P.randomize_tc + P.relax_prep_tc) * tc + std::log(P.nu_0 / P.nu_init) / (P.prep_rate_tc / tc);
  return t;
}

std::vector<json> run_protocol_locked(const RunConfig& cfg, const std::string& outdir, const RunOptions& opt,
                                      std::chrono::steady_clock::time_point wall0, const RunLog& log, bool& claimed) {
  const auto& P = cfg.protocol;
  const auto& M = cfg.mixture;
  const RunPaths paths(outdir);
  const std::string cfg_text = claim_run_config(cfg, outdir, paths);
  claimed = true;
  fs::create_directories(paths.checkpoint);
  std::vector<double> nus = P.nu_states;
  std::sort(nus.begin(), nus.end(), std::greater<>());

  // ---- finished states (each one checked), and whether the whole run is finished ----
  std::vector<std::optional<json>> done(nus.size());
  bool all_done = true;
  for (std::size_t i = 0; i < nus.size(); ++i) {
    done[i] = read_checkpoint_json(paths.state_row(nus[i]),
                                   [&](const json& j) { return state_row_problem(j, nus[i], M); });
    all_done = all_done && done[i].has_value();
  }
  if (all_done && run_is_finished(outdir) && run_json_ok(paths.run_json())) {
    log.line("granmix: " + outdir + " holds the finished run of this configuration: nothing to do (its files are "
             "left as they are)", true);
    std::vector<json> rows;
    for (auto& r : done) rows.push_back(*r);
    add_predictions(rows);
    return rows;
  }

  StageTimings timings(paths.timings(), wall0);
  const std::string label = opt.label.empty() ? "[n_b=" + std::to_string(M.n_b) + "]" : opt.label;
  ProgressLine progress(label, opt.progress, &log, M.r_a);
  InterruptNote interrupt(log);
  interrupt.kept(outdir, kept_text(paths, nus));
  PVRecorder pv;
  pv.r_a = M.r_a;
  Stages st(cfg, {&progress, &pv});
  // the trajectory of the preparation, loading and unloading (output.trajectory_every)
  std::optional<TrajectoryRecorder> trajectory;
  if (cfg.output.trajectory_every > 0) {
    trajectory.emplace((paths.dir / "trajectory.h5").string(), cfg.output.trajectory_every * st.tc_aa);
    st.observers.push_back(&*trajectory);
  }
  json unloaded;
  if (fs::exists(paths.unloaded()) || !all_done) unloaded = read_unloaded(paths, nus, done);
  {
    // where the run starts from: a person must see what a resumed run reuses (even --quiet)
    const bool prepared = fs::exists(paths.prepared());
    const int states_todo = int(std::count(done.begin(), done.end(), std::nullopt));
    progress.plan(unloaded.is_null() && !all_done ? dynamics_seconds(P, st.tc_aa, prepared) : 0.0, states_todo);
    std::string from;
    if (!unloaded.is_null()) from = "the unloading (checkpoint/unloaded.json, nu_c and the captured states)";
    else if (prepared) from = "the prepared state at nu_0 (checkpoint/prepared.h5): loading and unloading again";
    const int n_done = int(nus.size()) - states_todo;
    if (n_done > 0)
      from += (from.empty() ? "" : "; ") + std::to_string(n_done) + " of " + std::to_string(nus.size()) +
              " states finished";
    if (!from.empty()) log.line("granmix: " + label + " resuming " + outdir + " from " + from, true);
    else
      log.line("granmix: " + label + " starting " + outdir + ": " + std::to_string(M.n_a + M.n_b) + " particles, " +
               std::to_string(nus.size()) + " states, version " + version());
    if (const std::string d = derived_mixture_text(M); !d.empty()) log.line("granmix: " + label + " mixture: " + d);
  }
  if (unloaded.is_null() && !all_done) {
    // ---- preparation: randomize, compress to nu_0, relax ----
    const Prepared prep = prepare(st, paths, pv, timings, [&] { interrupt.kept(outdir, kept_text(paths, nus)); });
    // ---- load to nu_max, unload to nu_0 (and on to nu_c), capturing the states on the way down ----
    unloaded = load_and_unload(st, prep.state, nus, paths, pv, timings);
    write_file_atomically(paths.pv(), PVRecorder::header() + prep.pv_lines + pv.rows_csv());
    write_file_atomically(paths.unloaded(), unloaded.dump(1));
    interrupt.kept(outdir, kept_text(paths, nus));
    test_hook_after_write(paths.unloaded());
  }
  progress.dynamics_done();
  pv.rows.clear();
  st.observers = {&progress};  // relaxations are not part of the p-V curve (nor of the trajectory)
  if (trajectory) trajectory->flush();

  // ---- every captured state: relax, analyse, perturb for K, and the beta -> 1 limit ----
  std::vector<json> rows;
  for (std::size_t i = 0; i < nus.size(); ++i) {
    const double nu = nus[i];
    if (done[i]) {
      rows.push_back(*done[i]);
      continue;
    }
    const std::string tag = RunPaths::tag(nu);
    progress.state_started(tag);
    const Snapshot captured = read_snapshot(paths.unload_snapshot(nu));
    progress.begin_stage("relax " + tag, nu);
    // the certificate and the elastic tensor (linear response) model frictionless contacts: a
    // frictional state has neither (docs/user-guide.md, "Friction")
    const bool frictional = st.cfg.material.frictional();
    StateResult res = relax_and_measure(st, captured, P.dnu / nu, tag, frictional ? nullptr : &opt.certify,
                                        opt.relax_further);
    json row = flatten(res.row);
    if (P.elastic_tensor && !frictional) row.update(elastic_tensor_columns(st, res.relaxed));
    if (P.remove_fines_state) add_beta1_limit(st, res.relaxed, nu, paths, row);
    add_mixture_columns(M, nu, unloaded, row);
    write_state(paths, nu, res.relaxed, row);
    rows.push_back(row);
    timings.lap("state_" + tag + "_s");
    interrupt.kept(outdir, kept_text(paths, nus));
    progress.state_done(tag);
    test_hook_after_write(paths.state_row(nu));
  }
  progress.finish();

  // ---- the tables: states.csv with the paper's predictions, then run.json ----
  add_predictions(rows);
  write_rows_csv(paths.states(), rows, state_columns());
  test_hook_after_write(paths.states());
  const auto [cpu_s, wall_s] = timings.totals();
  json info{{"version", version()},
            {"config", cfg_text},
            {"seed", M.seed},
            {"mixture", mixture_json(M)},
            {"t_c_AA", st.tc_aa},
            {"unloading", unloaded},
            {"timings_s", timings.wall_seconds()},
            {"cpu_timings_s", timings.cpu_seconds()},
            {"cpu_s", cpu_s},
            {"wall_s", wall_s}};
  write_file_atomically(paths.run_json(), info.dump(1));
  log.line(label + " finished: " + std::to_string(rows.size()) + " states in states.csv, run.json (wall " +
           format_duration(wall_s) + ", CPU " + format_duration(cpu_s) + " over every session)");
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
  std::unique_ptr<RunLog> log;
  bool claimed = false;  // claim_run_config accepted the directory (false: refused, or not reached)
  // a start that fails before any work leaves nothing behind: no config.toml that would block
  // the next start, no log.txt this call made, and no directory if this call made it
  auto undo_failed_start = [&] {
    std::error_code ec;
    if (log && log->created() && (!claimed || !run_has_results(outdir))) fs::remove(dir / "log.txt", ec);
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
    log = std::make_unique<RunLog>(RunPaths(outdir).log(), opt.progress);
    return run_protocol_locked(cfg, outdir, opt, wall0, *log, claimed);
  } catch (const std::exception& e) {
    if (log) log->note(std::string("granmix: error: ") + e.what());  // stderr gets it from the caller
    undo_failed_start();
    throw;
  } catch (...) {
    undo_failed_start();
    throw;
  }
}

}  // namespace granmix
