// The version string recorded in every run's output and printed by `granmix --version`:
// the project version and `git describe` of the source tree at configure time.
#pragma once

namespace granmix {

/// e.g. "0.1.0+310a84f" or "0.1.0+310a84f-dirty".
const char* version();

}  // namespace granmix
