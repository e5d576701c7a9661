// A LAMMPS input deck that runs granmix's protocol with granmix's physics, for systems larger
// than one machine's memory (`granmix lammps-deck`, docs/user-guide.md; the comparison with
// granmix is docs/validation.md "LAMMPS deck"). Code: src/protocol/lammps_deck.cpp.
#pragma once
#include <string>
#include <vector>

#include "granmix/config.hpp"
#include "granmix/snapshot.hpp"

namespace granmix {

/// The deck of one mixture (cfg.mixture: n_b, seed) and the gas it starts from.
struct LammpsDeck {
  std::string name;          ///< the deck is the file in.<name>
  std::string text;          ///< the input deck
  Snapshot gas;              ///< the random gas of granmix's run of cfg, written as kLammpsGasFile
  std::vector<double> nus;   ///< the stops on the unloading, descending
  double dt = 0;             ///< time step (s): dt_fraction times the shortest contact duration
  double tc_aa = 0;          ///< t_c(AA) (s)
};

/// The data file the deck reads: granmix's own random gas of the same configuration and seed.
inline constexpr const char* kLammpsGasFile = "gas.data";
/// The p-V samples of the unloading the deck writes ("step time nu P p_n" per line, P in Pa).
inline constexpr const char* kLammpsPvFile = "pv_unload.txt";
/// What the deck writes last, when every state is done.
inline constexpr const char* kLammpsDoneFile = "done.txt";

/// The relaxed state at the stop nu, as the deck writes it: "state_0.8000.data".
std::string lammps_state_file(double nu);
/// The bulk-modulus probe of that state ("state_0.8000.txt": a header line and one line of
/// nu P P_perturbed dnu p_n K contacts).
std::string lammps_probe_file(double nu);

/// The deck for cfg (checked as for `granmix run`). Refuses with std::invalid_argument what
/// it cannot express in LAMMPS' pair granular: a law other than linear, mass_scaling != 1,
/// relax_method = "damped". `name` must be a plain file-name part ([A-Za-z0-9_.-]).
LammpsDeck make_lammps_deck(const RunConfig& cfg, const std::string& name);

/// Writes dir/in.<name> and dir/gas.data (each atomically; dir is created when missing).
void write_lammps_deck(const LammpsDeck& deck, const std::string& dir);

}  // namespace granmix
