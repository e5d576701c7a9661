// What the runner does with the equilibrium certificate of a relaxed state (private to
// src/protocol): accept the Newton-polished state (protocol.accept_polished) when the polish
// kept the contact network, and relax a failing state further by FIRE before reporting it.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "granmix/run.hpp"
#include "stages.hpp"

namespace granmix {

/// Certifies `relaxed`, the state of `sys` just relaxed by the Driver `d`; a state that fails
/// on the residual or the correction is relaxed further by FIRE (10x tighter force tolerance
/// each time, at most `relax_further` times; `relaxed` becomes the new state of `sys`) and
/// certified again. With protocol.accept_polished, `relaxed` becomes the Newton-polished state
/// when the solve converged without a contact change between non-rattlers. Returns the eq_*
/// (and polish_*) columns of the last certificate, eq_attempts and eq_further_steps; warns on
/// stderr when the state still fails. `tag` names the state in messages.
nlohmann::json certify_relaxed(const Stages& st, const RunOptions::Certifier& certify, System& sys, Driver& d,
                               Snapshot& relaxed, const std::string& tag, int relax_further);

}  // namespace granmix
