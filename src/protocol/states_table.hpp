// The rows of states.csv (private to src/protocol; write_rows_csv, read_rows_csv and
// state_columns are public in granmix/run.hpp): a state's nested results flattened to one
// row, and the check of a finished row read back from its checkpoint.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "granmix/config.hpp"

namespace granmix {

/// The scalars of `j` as one flat object, nested keys joined by '_' ({"relax": {"steps": 3}}
/// -> {"relax_steps": 3}); arrays (tensors, per-particle values) are left out: they stay in
/// the snapshot and its JSON, not in the table.
nlohmann::json flatten(const nlohmann::json& j, const std::string& prefix = "");

/// Why `row` (read from state_<tag>.json) cannot be the finished row of state `nu` of the
/// mixture `M`; empty when it can.
std::string state_row_problem(const nlohmann::json& row, double nu, const MixtureConfig& M);

}  // namespace granmix
