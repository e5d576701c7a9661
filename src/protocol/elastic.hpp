// The elastic-tensor columns of a relaxed state (private to src/protocol; the perturbation
// tensor is elastic_perturbation in granmix/run.hpp).
#pragma once
#include <nlohmann/json.hpp>

#include "granmix/snapshot.hpp"
#include "stages.hpp"

namespace granmix {

/// The linear-response tensor of `relaxed` as states.csv records it (docs/format.md), in the
/// law's reduced unit with r_A as K: G (Voigt average), G_pure_shear, C11 .. C66 (the 21
/// entries C_ab, a <= b), elastic_anisotropy, elastic_zener, elastic_ok, elastic_seconds, and
/// elastic_error when the solve failed (the numbers then empty).
nlohmann::json elastic_tensor_columns(const Stages& st, const Snapshot& relaxed);

}  // namespace granmix
