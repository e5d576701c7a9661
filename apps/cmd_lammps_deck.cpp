// granmix lammps-deck CONFIG --out DIR : a LAMMPS input deck and the data file it reads, which
// run granmix's protocol with granmix's physics on LAMMPS (MPI) for one mixture of CONFIG.
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "granmix/config.hpp"
#include "granmix/lammps_deck.hpp"

namespace granmix::cli {
namespace {
Register reg("lammps-deck", "Write a LAMMPS input deck (and its data file) that runs the protocol of CONFIG",
             [](CLI::App& app) {
  struct Opts {
    std::string cfg, out, name;
    int n_b = 0;
    std::uint64_t seed = 0;
    CLI::Option *n_b_opt = nullptr, *seed_opt = nullptr;
  };
  auto o = std::make_shared<Opts>();
  app.add_option("config", o->cfg, "TOML configuration (as for granmix run)")->required();
  app.add_option("--out", o->out, "directory of the deck (created when missing)")->required();
  app.add_option("--name", o->name, "the deck is DIR/in.NAME (default: the configuration's file name stem)");
  o->n_b_opt = app.add_option("--n-b", o->n_b, "mixture.n_b instead of the configuration's (one point of a sweep)");
  o->seed_opt = app.add_option("--seed", o->seed, "mixture.seed instead of the configuration's");
  return [o] {
    RunConfig cfg = load_config(o->cfg, Check::keys);
    // as a sweep point sets it: replaces a mixture.size_ratio of the file
    if (o->n_b_opt->count()) cfg = with_settings(cfg, {{"mixture.n_b", std::to_string(o->n_b)}});
    if (o->seed_opt->count()) cfg.mixture.seed = o->seed;
    const std::string name = o->name.empty() ? std::filesystem::path(o->cfg).stem().string() : o->name;
    const LammpsDeck deck = make_lammps_deck(cfg, name);  // checks everything before anything is written
    write_lammps_deck(deck, o->out);
    std::cout << nlohmann::json{{"deck", (std::filesystem::path(o->out) / ("in." + name)).string()},
                                {"particles", deck.gas.size()},
                                {"states", deck.nus},
                                {"dt", deck.dt},
                                {"t_c_AA", deck.tc_aa}}
                     .dump()
              << std::endl;
  };
}, 92);
}  // namespace
}  // namespace granmix::cli
