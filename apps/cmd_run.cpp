// granmix run CONFIG.toml --out DIR   and   granmix sweep CONFIG.toml --out DIR
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "granmix/config.hpp"
#include "granmix/mixture.hpp"
#include "granmix/run.hpp"
#ifdef GRANMIX_HAVE_SUNDIALS
#include "granmix/kinsol_certificate.hpp"
#endif

namespace granmix::cli {
namespace {

/// The KINSOL equilibrium certificate for every relaxed state, when SUNDIALS is built in.
void plug_certificate(RunOptions& ro) {
#ifdef GRANMIX_HAVE_SUNDIALS
  ro.certify = kinsol_certifier();
#else
  (void)ro;
#endif
}

std::string self_exe() {
  std::error_code ec;
  auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the granmix executable (/proc/self/exe)");
  return p.string();
}

/// One line per state, headed by the states.csv names of its columns (r_B/r_A is size_ratio, X_S
/// x_s: the actual ones, after the rounding of n_b);
/// K and K_beta1 by the method in the last column (protocol.bulk_modulus), K_beta1_linear the
/// linear-response K_beta1 (when computed).
void print_table(const std::vector<nlohmann::json>& rows) {
  std::printf("%9s %6s %7s %6s %6s %7s %7s %8s %9s %9s %14s %7s %s\n", "N_B_total", "seed", "r_B/r_A", "X_S", "nu",
              "C_star", "nu_star", "p", "K", "K_beta1", "K_beta1_linear", "nu_c", "K_method");
  for (const auto& r : rows) {
    auto g = [&](const char* k) { return r.contains(k) && r[k].is_number() ? r[k].get<double>() : NAN; };
    const std::string method = r.contains("K_method") && r["K_method"].is_string() ? r["K_method"].get<std::string>() : "-";
    std::printf("%9.0f %6.0f %7.4f %6.4f %6.3f %7.3f %7.4f %8.5f %9.5f %9.5f %14.5f %7.4f %s\n", g("N_B_total"),
                g("seed"), g("size_ratio"), g("x_s"), g("nu"), g("C_star"), g("nu_star"), g("p"), g("K"), g("K_beta1"), g("K_beta1_linear"),
                g("nu_c"), method.c_str());
  }
}

/// The options `run` and `sweep` share: CONFIG, --out, --quiet; returns what the command runs.
struct CommonOptions {
  std::string cfg, out;
  bool quiet = false;
};
std::shared_ptr<CommonOptions> add_common_options(CLI::App& app, const char* config_help) {
  auto o = std::make_shared<CommonOptions>();
  app.add_option("config", o->cfg, config_help)->required();
  app.add_option("--out", o->out, "output directory")->required();
  app.add_flag("--quiet", o->quiet, "no progress on stderr, only warnings and errors (DIR/log.txt is written all the same)");
  add_threads_option(app);
  return o;
}
/// --out must be valid UTF-8: the summary line (JSON) names it, and a path JSON cannot hold
/// would otherwise fail only after the whole run.
void check_out_path(const std::string& out) {
  try {
    (void)nlohmann::json(out).dump();
  } catch (const nlohmann::json::exception&) {
    throw UsageError("--out: the path is not valid UTF-8 (granmix records paths as UTF-8 JSON): use a "
                                "UTF-8 name");
  }
}
void finish(const std::vector<nlohmann::json>& rows, const std::string& out) {
  print_table(rows);
  std::cout << nlohmann::json{{"states", rows.size()}, {"out", out}}.dump() << std::endl;
}

Register reg_run("run", "The paper's protocol for one mixture (resumes an interrupted run in DIR)", [](CLI::App& app) {
  auto o = add_common_options(app, "TOML configuration (an empty file is the paper's reference case)");
  return [o] {
    check_out_path(o->out);
    RunOptions ro;
    ro.progress = !o->quiet;
    plug_certificate(ro);
    const RunConfig cfg = load_config(o->cfg, Check::run);
    check_memory(cfg, Check::run);
    finish(run_protocol(cfg, o->out, ro), o->out);
  };
}, 40);

Register reg_sweep("sweep", "Run the protocol for every point (n_b, or the keys of sweep.grid or sweep.points) and seed of [sweep]; resumable", [](CLI::App& app) {
  auto o = add_common_options(app, "TOML configuration with a [sweep] section");
  auto combine = std::make_shared<bool>(false);
  auto rerun = std::make_shared<bool>(false);
  auto list = std::make_shared<bool>(false);
  auto point = std::make_shared<std::size_t>(0);
  auto* c = app.add_flag("--combine-only", *combine,
                         "start no run: combine the finished runs of the grid into DIR/states.csv (partial results)");
  auto* r = app.add_flag("--rerun-changed", *rerun,
                         "a run directory holding results of another configuration than the sweep gives it is renamed "
                         "DIR.stale-<time> (not deleted) and run again (default: an error naming the differing keys)");
  r->excludes(c);
  auto* l = app.add_flag("--list", *list,
                         "start no run: print the grid, one line per run: INDEX DIR [KEY=VALUE...] n_b=N seed=S "
                         "status=finished|partial|todo (KEY=VALUE: the point's keys of sweep.grid or sweep.points)");
  l->excludes(c)->excludes(r);
  app.add_option("--point", *point,
                 "run only the grid point INDEX (0-based, as --list numbers them; a Slurm array task: "
                 "--point $SLURM_ARRAY_TASK_ID); points run at the same time on hosts sharing DIR; no combining")
      ->check(CLI::NonNegativeNumber)
      ->excludes(c)
      ->excludes(l);
  return [o, combine, rerun, list, point, &app] {
    check_out_path(o->out);
    RunOptions ro;
    ro.progress = !o->quiet;
    ro.combine_only = *combine;
    ro.rerun_changed = *rerun;
    const RunConfig cfg = load_config(o->cfg, Check::sweep);
    if (*list) {
      for (const auto& p : sweep_grid(cfg, o->out)) {
        std::string keys;  // a grid of sweep.n_b: n_b alone, as before sweep.grid existed
        if (!cfg.sweep.n_b_grid())
          for (const auto& x : p.settings) keys += x.key + "=" + x.value + " ";
        std::printf("%zu %s %sn_b=%d seed=%llu status=%s\n", p.index, p.dir.c_str(), keys.c_str(), p.n_b,
                    (unsigned long long)p.seed, sweep_point_status(p).c_str());
      }
      return;
    }
    if (app.count("--point")) {
      const auto grid = sweep_grid(cfg, o->out);
      if (*point < grid.size()) {  // the memory of this one run (run_sweep_point names a wrong index)
        check_memory(sweep_point_config(cfg, grid[*point]), Check::run);
      }
      const auto rows = run_sweep_point(cfg, o->out, self_exe(), *point, ro);
      finish(rows, grid[*point].dir);
      return;
    }
    if (!ro.combine_only) check_memory(cfg, Check::sweep);
    run_sweep(cfg, o->out, self_exe(), ro);
    finish(read_rows_csv((std::filesystem::path(o->out) / "states.csv").string()), o->out);
  };
}, 41);

}  // namespace
}  // namespace granmix::cli
