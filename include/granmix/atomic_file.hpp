// Whole-file writes that never leave a half-written file under the final name.
#pragma once
#include <string>

namespace granmix {

/// Writes text to `path` through a temporary file renamed into place; on failure the
/// temporary is removed and std::runtime_error names the path.
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace granmix
