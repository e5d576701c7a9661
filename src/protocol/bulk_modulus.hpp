// The bulk modulus of a relaxed state (private to src/protocol; bulk_modulus_columns in
// granmix/run.hpp is the public entry): the paper's perturbation K, the linear-response K of
// the static contact network, and the choice and cross-check between them.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "granmix/snapshot.hpp"
#include "stages.hpp"

namespace granmix {

/// The bulk modulus columns of the relaxed state `relaxed` (nested: relax_perturb is an
/// object; see bulk_modulus_columns in run.hpp for the flattened columns): by
/// protocol.bulk_modulus, the other method too with bulk_modulus_crosscheck or when the first
/// one fails. `dnu_rel` = d nu / nu of the perturbation; `tag` names the state in messages.
nlohmann::json modulus_columns(const Stages& st, const Snapshot& relaxed, double dnu_rel, const std::string& tag);

}  // namespace granmix
