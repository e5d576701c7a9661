// granmix run: the paper's protocol for one mixture, with checkpoints (section 3 of the paper,
// spec.md "Protocol"). Layout of a run directory:
//   config.toml            the resolved configuration (a resumed run must match it)
//   checkpoint/prepared.h5 relaxed state at nu_0 after the preparation
//   checkpoint/unload_nu*.h5 + checkpoint/unloaded.json  captured unloading states, nu_c
//   state_nu*.h5 + state_nu*.json  each relaxed state and its finished row
//   pv.csv, states.csv, run.json   written when the run completes
#include "granmix/run.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <numbers>
#include <set>
#include <sstream>

#include "granmix/analysis.hpp"
#include "granmix/atomic_file.hpp"
#include "granmix/fire.hpp"
#include "granmix/linear_response.hpp"
#include "granmix/mixture.hpp"
#include "granmix/protocol.hpp"
#include "granmix/xdmf.hpp"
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

/// p_n below which the unloading packing counts as unjammed (spec.md: nu_c is where the
/// pressure vanishes on the unloading branch).
constexpr double kJammingThreshold = 1e-5;

/// Samples of the p-V curve (every pv_every_tc) during the protocol.
class PVRecorder final : public Observer {
 public:
  void sample(const System& sys, const std::string& stage, double) override {
    const double k = sys.material.stiffness;
    rows.push_back({stage, sys.time, sys.volume_fraction(), sys.pressure(), 0.0, sys.kinetic_energy(),
                    sys.stats().potential, double(sys.stats().contacts)});
    rows.back().p_n = 2.0 * r_a * rows.back().P / k;
  }
  struct Row {
    std::string stage;
    double time, nu, P, p_n, ke, pe, contacts;
  };
  std::vector<Row> rows;
  double r_a = 0;
  std::string csv() const {
    std::ostringstream o;
    o.precision(10);
    o << "stage,time,nu,P,p_n,kinetic_energy,potential_energy,contacts\n";
    for (const auto& r : rows)
      o << r.stage << ',' << r.time << ',' << r.nu << ',' << r.P << ',' << r.p_n << ',' << r.ke << ',' << r.pe << ','
        << r.contacts << '\n';
    return o.str();
  }
};

/// nu_c from the unloading branch: where p_n first drops below `threshold` (linear
/// interpolation between samples), and a linear fit of p_n(nu) over 1e-4 < p_n < 2e-3
/// extrapolated to p_n = 0.
std::pair<double, double> jamming_point(const std::vector<PVRecorder::Row>& rows, double threshold) {
  double nu_thr = NAN;
  const PVRecorder::Row* prev = nullptr;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (const auto& r : rows) {
    if (r.stage != "unload") continue;
    if (std::isnan(nu_thr) && prev && prev->p_n >= threshold && r.p_n < threshold) {
      const double t = (prev->p_n - threshold) / (prev->p_n - r.p_n);
      nu_thr = prev->nu + t * (r.nu - prev->nu);
    }
    if (r.p_n > 1e-4 && r.p_n < 2e-3) { sx += r.nu; sy += r.p_n; sxx += r.nu * r.nu; sxy += r.nu * r.p_n; ++n; }
    prev = &r;
  }
  double nu_fit = NAN;
  if (n >= 3) {
    const double b = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    const double a = (sy - b * sx) / n;
    if (b > 0) nu_fit = -a / b;
  }
  return {nu_thr, nu_fit};
}

struct Stages {
  const RunConfig& cfg;
  double tc_aa;          // t_c(AA), s
  SystemOptions sysopt;
  std::vector<Observer*> observers;

  System make_system(const Snapshot& s) const {
    System sys(s, sysopt);
    if (cfg.protocol.mass_scaling != 1.0) sys.scale_mass(kSpeciesB, cfg.protocol.mass_scaling);
    return sys;
  }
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
  RelaxResult relax(Driver& d, const std::string& stage) const {
    if (cfg.protocol.relax_method == "damped") return d.relax_damped(criteria(), stage);
    // FIRE minimises the elastic energy at fixed box (docs/equilibrium.md)
    System& sys = d.system();
    FireOptions fo;
    fo.residual_tol = cfg.protocol.relax_force_tol;
    fo.max_steps = std::int64_t(cfg.protocol.relax_max_tc * tc_aa / d.dt());
    fo.dt0 = 0.0;  // FIRE picks its own step (uniform masses in the minimisation)
    const FireResult fr = fire_relax(sys, fo);
    RelaxResult r;
    r.method = "fire";
    r.converged = fr.converged;
    r.steps = fr.steps;
    r.time = double(fr.steps) * d.dt();
    r.ke_ratio = 0.0;
    r.force_ratio = static_residual(sys).max_force_ratio;
    return r;
  }
};

json relax_json(const RelaxResult& r, double tc) {
  return {{"converged", r.converged}, {"time_tc", r.time / tc}, {"steps", r.steps}, {"ke_ratio", r.ke_ratio},
          {"force_ratio", r.force_ratio}, {"method", r.method}};
}

/// Relaxes `start`, analyses it, perturbs it by dnu and relaxes again; returns the row and the
/// relaxed snapshot. The perturbation keeps nu as the state's nominal value.
struct StateResult {
  json row;
  Snapshot relaxed;
};

StateResult relax_and_measure(const Stages& st, const Snapshot& start, double nu_nominal, double dnu,
                              const std::string& tag) {
  System sys = st.make_system(start);
  Driver d = st.make_driver(sys);
  const RelaxResult r0 = st.relax(d, "relax " + tag);
  const Snapshot s0 = sys.snapshot();
  const StaticAnalysis a0 = analyze_static(s0, st.cfg.protocol.detector);
  // pure volumetric perturbation: nu -> nu + dnu
  const double nu_now = sys.volume_fraction();
  const double sc = std::cbrt(nu_now / (nu_now + dnu));
  sys.scale_box({sc, sc, sc});
  Driver d1 = st.make_driver(sys);
  const RelaxResult r1 = st.relax(d1, "perturb " + tag);
  const StaticAnalysis a1 = analyze_static(sys.snapshot(), st.cfg.protocol.detector);
  const double k = s0.material.stiffness;
  const double ra = a0.r_A;
  const double scale = 2.0 * ra / k * nu_now / dnu;
  StateResult out;
  out.relaxed = s0;
  json& row = out.row;
  row = to_json_object(a0);
  row["K"] = scale * (a1.P - a0.P);
  row["K_AA"] = scale * (a1.P_type[0] - a0.P_type[0]);
  row["K_AB"] = scale * (a1.P_type[1] - a0.P_type[1]);
  row["K_BB"] = scale * (a1.P_type[2] - a0.P_type[2]);
  row["K_contacts_changed"] = double(a1.contacts) - double(a0.contacts);
  row["relax"] = relax_json(r0, st.tc_aa);
  row["relax_perturb"] = relax_json(r1, st.tc_aa);
  row["nu_nominal"] = nu_nominal;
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

const std::vector<std::string>& state_columns() {
  static const std::vector<std::string> c{"N_B_total", "beta", "size_ratio", "nu", "seed", "C_star", "nu_star",
                                          "Fv", "p_n", "p", "K", "K_AA", "K_AB", "K_BB", "nu_c"};
  return c;
}

std::vector<json> run_protocol(const RunConfig& cfg, const std::string& outdir, const RunOptions& opt) {
  const auto wall0 = std::chrono::steady_clock::now();
  fs::create_directories(fs::path(outdir) / "checkpoint");
  // what identifies the run: everything but the [sweep] section (runs of different sweeps may
  // share a directory, one per (n_b, seed))
  RunConfig run_cfg = cfg;
  run_cfg.sweep = SweepConfig{};
  const std::string cfg_text = to_toml(run_cfg);
  const std::string cfg_path = (fs::path(outdir) / "config.toml").string();
  if (fs::exists(cfg_path)) {
    if (read_text(cfg_path) != cfg_text)
      throw std::runtime_error("output directory " + outdir +
                               " holds a run with a different configuration: use another --out or delete it");
  } else {
    write_file_atomically(cfg_path, cfg_text);
  }
  const auto& P = cfg.protocol;
  const auto& M = cfg.mixture;
  ProgressLine progress(opt.label.empty() ? "[n_b=" + std::to_string(M.n_b) + "]" : opt.label, opt.progress);
  PVRecorder pv;
  pv.r_a = M.r_a;
  Stages st{cfg, cfg.material.contact_duration(M.r_a, M.r_a), {}, {&progress, &pv}};
  st.sysopt.detector = P.detector;
  st.sysopt.skin_factor = P.skin;
  json timings = json::object();
  auto lap = [&, t = std::chrono::steady_clock::now()](const std::string& name) mutable {
    const auto now = std::chrono::steady_clock::now();
    timings[name] = std::chrono::duration<double>(now - t).count();
    t = now;
  };
  const fs::path ck = fs::path(outdir) / "checkpoint";
  std::vector<double> nus = P.nu_states;
  std::sort(nus.begin(), nus.end(), std::greater<>());
  json unloaded;
  const std::string unloaded_path = (ck / "unloaded.json").string();
  if (fs::exists(unloaded_path)) {
    unloaded = json::parse(read_text(unloaded_path));
  } else {
    // ---- preparation: randomize, compress to nu_0, relax ----
    Snapshot prepared;
    const std::string prep_path = (ck / "prepared.h5").string();
    if (fs::exists(prep_path)) {
      prepared = read_snapshot(prep_path);
    } else {
      const double speed = P.gas_speed > 0 ? P.gas_speed : 2.0 * M.r_a / (100.0 * st.tc_aa);
      System sys = st.make_system(make_random_gas(M, cfg.material, P.nu_init, speed));
      Driver d = st.make_driver(sys);
      d.run(P.randomize_tc * st.tc_aa, "randomize");
      d.deform_to(P.nu_0, P.prep_rate_tc / st.tc_aa, "prepare");
      d.run(P.relax_prep_tc * st.tc_aa, "relax nu_0");
      prepared = sys.snapshot();
      prepared.stage = "prepared";
      write_snapshot(prep_path, prepared);
      lap("prepare_s");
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
      write_snapshot((ck / ("unload_nu" + nu_tag(nu) + ".h5")).string(), s);
    }
    d.deform_to(P.nu_0, rate, "unload");
    // a small or fine-rich packing can jam below nu_0: keep unloading until p_n vanishes
    auto jam = jamming_point(pv.rows, kJammingThreshold);
    for (double nu = P.nu_0 - 0.005; std::isnan(jam.first) && nu > 0.5; nu -= 0.005) {
      d.deform_to(nu, rate, "unload");
      jam = jamming_point(pv.rows, kJammingThreshold);
    }
    lap("load_unload_s");
    const auto [nu_c, nu_c_fit] = jam;
    unloaded = {{"nu_c", nu_c}, {"nu_c_fit", nu_c_fit}, {"steps", d.steps()}, {"dt", d.dt()}};
    write_file_atomically((fs::path(outdir) / "pv.csv").string(), pv.csv());
    write_file_atomically(unloaded_path, unloaded.dump(1));
  }
  pv.rows.clear();
  st.observers = {&progress};  // relaxations are not part of the p-V curve
  // ---- every captured state: relax, analyse, perturb for K, and the beta -> 1 limit ----
  std::vector<json> rows;
  for (double nu : nus) {
    const std::string tag = "nu" + nu_tag(nu);
    const std::string row_path = (fs::path(outdir) / ("state_" + tag + ".json")).string();
    if (fs::exists(row_path)) {
      rows.push_back(json::parse(read_text(row_path)));
      continue;
    }
    const Snapshot captured = read_snapshot((ck / ("unload_" + tag + ".h5")).string());
    StateResult res = relax_and_measure(st, captured, nu, P.dnu, tag);
    json row = flatten(res.row);
    // linear-response K of the same static state (docs/equilibrium.md), beside the
    // perturbation K of the paper
    try {
      const BulkModulus lk = linear_bulk_modulus(res.relaxed);
      row["K_linear"] = lk.K;
      row["K_linear_AA"] = lk.K_part[0];
      row["K_linear_AB"] = lk.K_part[1];
      row["K_linear_BB"] = lk.K_part[2];
      row["K_linear_affine"] = lk.K_affine;
      row["K_linear_ok"] = lk.ok;
      row["K_linear_seconds"] = lk.seconds;
    } catch (const std::exception& e) {
      row["K_linear_error"] = e.what();
    }
    if (opt.certify) {
      for (const auto& [k, v] : opt.certify(res.relaxed)) row[k] = v;
      if (row.value("eq_passes", 0.0) != 1.0)
        std::fprintf(stderr, "granmix: warning: state %s failed its equilibrium certificate (see eq_* columns)\n",
                     tag.c_str());
    }
    if (P.remove_fines_state) {
      Snapshot a_only = res.relaxed;
      Snapshot f;
      f.box = a_only.box;
      f.material = a_only.material;
      for (std::size_t i = 0; i < a_only.size(); ++i)
        if (a_only.species[i] == kSpeciesA) {
          f.position.push_back(a_only.position[i]);
          f.radius.push_back(a_only.radius[i]);
          f.species.push_back(0);
          f.velocity.push_back(a_only.velocity.empty() ? Vec3{} : a_only.velocity[i]);
        }
      const double nu_a = [&] {
        double v = 0;
        for (double r : f.radius) v += 4.0 / 3.0 * std::numbers::pi * r * r * r;
        return v / f.box.volume();
      }();
      StateResult lim = relax_and_measure(st, f, nu_a, P.dnu * nu_a / nu, tag + " A only");
      row["K_beta1"] = lim.row["K"];
      // the A-only packing sits closer to jamming (nu / 1.05): the finite perturbation can
      // rearrange it, so the linear-response K of the same relaxed state is given beside it
      try {
        const BulkModulus lk = linear_bulk_modulus(lim.relaxed);
        row["K_beta1_linear"] = lk.ok ? lk.K : NAN;
      } catch (const std::exception&) {
        row["K_beta1_linear"] = NAN;
      }
      row["nu_beta1"] = nu_a;
      row["C_star_beta1"] = lim.row["C_star"];
      row["p_beta1"] = lim.row["p"];
    }
    row["N_B_total"] = M.n_b;
    row["N_A_total"] = M.n_a;
    row["beta"] = M.beta();
    row["size_ratio"] = M.size_ratio();
    row["seed"] = M.seed;
    row["nu_nominal"] = nu;
    row["nu_c"] = unloaded["nu_c"];
    row["nu_c_fit"] = unloaded["nu_c_fit"];
    Snapshot out = res.relaxed;
    out.stage = "relaxed";
    for (auto& [k, v] : row.items())
      if (v.is_number()) out.attributes[k] = v.get<double>();
    const std::string snap_path = (fs::path(outdir) / ("state_" + tag + ".h5")).string();
    write_snapshot(snap_path, out);
    write_xdmf(snap_path, out);  // so ParaView opens the snapshot
    write_file_atomically(row_path, row.dump(1));
    rows.push_back(row);
    lap("state_" + tag + "_s");
  }
  progress.finish();
  add_predictions(rows);
  write_rows_csv((fs::path(outdir) / "states.csv").string(), rows, state_columns());
  json info{{"version", GRANMIX_VERSION},
            {"config", cfg_text},
            {"seed", M.seed},
            {"t_c_AA", st.tc_aa},
            {"unloading", unloaded},
            {"timings_s", timings},
            {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count()}};
  write_file_atomically((fs::path(outdir) / "run.json").string(), info.dump(1));
  return rows;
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
