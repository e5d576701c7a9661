// granmix run CONFIG.toml --out DIR   and   granmix sweep CONFIG.toml --out DIR
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "granmix/config.hpp"
#include "granmix/run.hpp"
#ifdef GRANMIX_HAVE_SUNDIALS
#include "granmix/equilibrium.hpp"
#endif

namespace granmix::cli {
namespace {

/// The KINSOL equilibrium certificate for every relaxed state, when SUNDIALS is built in.
void plug_certificate(RunOptions& ro) {
#ifdef GRANMIX_HAVE_SUNDIALS
  ro.certify = [](const Snapshot& s) {
    const Certificate c = certify_equilibrium(s);
    auto a = c.attributes("eq_");
    a["eq_passes"] = c.passes ? 1.0 : 0.0;
    return a;
  };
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

void print_table(const std::vector<nlohmann::json>& rows) {
  std::printf("%8s %6s %6s %6s %7s %7s %8s %9s %9s %7s\n", "N_B", "seed", "r_B/r_A", "nu", "C*", "nu*", "p", "K",
              "Kl_beta1", "nu_c");
  for (const auto& r : rows) {
    auto g = [&](const char* k) { return r.contains(k) && r[k].is_number() ? r[k].get<double>() : NAN; };
    std::printf("%8.0f %6.0f %6.3f %6.3f %7.3f %7.4f %8.5f %9.5f %9.5f %7.4f\n", g("N_B_total"), g("seed"),
                g("size_ratio"), g("nu"), g("C_star"), g("nu_star"), g("p"), g("K"), g("K_beta1_linear"), g("nu_c"));
  }
}

Register reg_run("run", "The paper's protocol for one mixture (resumes an interrupted run in DIR)", [](CLI::App& app) {
  struct Opt { std::string cfg, out; bool quiet = false; };
  auto o = std::make_shared<Opt>();
  app.add_option("config", o->cfg, "TOML configuration (an empty file is the paper's reference case)")->required();
  app.add_option("--out", o->out, "output directory")->required();
  app.add_flag("--quiet", o->quiet, "no progress line");
  return [o] {
    const RunConfig cfg = load_config(o->cfg);
    RunOptions ro;
    ro.progress = !o->quiet;
    plug_certificate(ro);
    const auto rows = run_protocol(cfg, o->out, ro);
    print_table(rows);
    std::cout << nlohmann::json{{"states", rows.size()}, {"out", o->out}}.dump() << std::endl;
  };
}, 40);

Register reg_sweep("sweep", "Run the protocol for every n_b (and seed) of [sweep]; resumable", [](CLI::App& app) {
  struct Opt { std::string cfg, out; bool quiet = false; };
  auto o = std::make_shared<Opt>();
  app.add_option("config", o->cfg, "TOML configuration with a [sweep] section")->required();
  app.add_option("--out", o->out, "output directory")->required();
  app.add_flag("--quiet", o->quiet, "no progress line");
  return [o] {
    const RunConfig cfg = load_config(o->cfg);
    RunOptions ro;
    ro.progress = !o->quiet;
    run_sweep(cfg, o->out, self_exe(), ro);
    const auto rows = read_rows_csv((std::filesystem::path(o->out) / "states.csv").string());
    print_table(rows);
    std::cout << nlohmann::json{{"states", rows.size()}, {"out", o->out}}.dump() << std::endl;
  };
}, 41);

}  // namespace
}  // namespace granmix::cli
