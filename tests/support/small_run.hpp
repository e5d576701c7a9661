// The smallest protocol run the runner tests use: 120 A + 6 B (monodisperse), one state at
// nu = 0.80, no beta -> 1 state (a few seconds), in a fresh temporary directory.
#pragma once
#include <filesystem>
#include <string>

#include "support/temp_dir.hpp"
#include "granmix/config.hpp"

namespace granmix::testing {

inline RunConfig small_run_config(const std::string& extra_protocol_lines = "") {
  return parse_config("[mixture]\nn_a = 120\nn_b = 6\n[protocol]\nnu_states = [0.80]\nremove_fines_state = false\n" +
                      extra_protocol_lines);
}


}  // namespace granmix::testing
