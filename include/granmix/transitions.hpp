// The two jamming transitions of a bidisperse mixture read off the relaxed states of a run
// (its states.csv rows, the unloading branch): the first, where the large particles' network
// forms, and the second, where the small particles jam into the large ones' skeleton
// (docs/analysis.md, "Jamming transitions from the states").
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace granmix {

/// Where a share of one species in the network crosses its threshold on a run's states.
struct TransitionPoint {
  double nu = 0;       ///< volume fraction of all particles at the crossing, interpolated (NaN: not found)
  /// nu* (non-rattlers only) at the crossing: the denser state's nu* scaled to the crossing's
  /// volume, nu*_above nu / nu_above (its network, compressed or dilated affinely)
  double nu_star = 0;
  std::string note;    ///< why nu is NaN; empty when found
};

struct JammingTransitions {
  TransitionPoint first;   ///< network_fraction_A crosses threshold_a
  TransitionPoint second;  ///< network_fraction_B crosses threshold_b
  /// network_fraction_B of the loosest state whose network_fraction_A >= threshold_a (the small
  /// particles jammed with the first network); NaN when no state is.
  double small_jammed_fraction = 0;
  std::size_t states = 0;
};

/// The first state, from the densest down, whose `column` is below `threshold` after one at or
/// above it; nu linearly interpolated in `column` between the two, nu* as TransitionPoint says. Rows need `nu`,
/// `nu_star` and `column` (numbers; a row without them is skipped).
TransitionPoint threshold_crossing(std::vector<nlohmann::json> rows, const std::string& column, double threshold);

/// Both transitions of one run's rows (any order).
JammingTransitions jamming_transitions(const std::vector<nlohmann::json>& rows, double threshold_a = 0.5,
                                       double threshold_b = 0.5);

/// The rows of a states.csv grouped by run (sweep_point, N_A_total, N_B_total, seed), each
/// run's transitions as one JSON object (its identifying columns, size_ratio, x_s, states,
/// phi_j1, phi_j1_star, phi_j2, phi_j2_star, small_jammed_fraction, nu_c, notes; NaN as null).
nlohmann::json transitions_json(const std::vector<nlohmann::json>& rows, double threshold_a = 0.5,
                                double threshold_b = 0.5);

}  // namespace granmix
