// Whole-file writes that never leave a half-written file under the final name.
//
// Every writer of granmix (snapshots, XDMF, LAMMPS data, JSON/CSV/TOML) goes through
// AtomicFile: the bytes go to a fresh temporary in the target's directory, created with
// O_CREAT|O_EXCL|O_NOFOLLOW under an unpredictable name (so nothing planted there in advance,
// symlink or file, is ever written through, and two writers never share a temporary); the
// temporary is fsync'ed, closed, renamed over the target, and the directory is fsync'ed. Any
// failed write, fsync or close throws std::runtime_error naming the target and the reason and
// removes the temporary; nothing is renamed then.
//
// A target that is a symbolic link is refused: rename() would replace the link itself, not
// the file it points to, which is never what a user who made the link wanted. Symbolic links
// in the directory part of the path are followed as usual (a run directory on scratch space).
#pragma once
#include <cstddef>
#include <string>
#include <string_view>

namespace granmix {

class AtomicFile {
 public:
  /// Creates the temporary next to `path`; throws when `path` is a symbolic link or a
  /// directory, or when the temporary cannot be created.
  explicit AtomicFile(std::string path);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  /// Removes the temporary unless commit() succeeded.
  ~AtomicFile();

  const std::string& path() const { return path_; }
  const std::string& temp_path() const { return tmp_; }

  /// Appends bytes to the temporary (all of them, or throws).
  void write(const void* data, std::size_t n);
  void write(std::string_view text) { write(text.data(), text.size()); }
  /// fsync, close, rename into place, fsync the directory. Throws (and removes the
  /// temporary) on any failure. Call once.
  void commit();

 private:
  [[noreturn]] void fail(const std::string& what, int err);
  void discard() noexcept;
  std::string path_, tmp_;
  int fd_ = -1;
  bool done_ = false;
};

/// Writes text to `path` through AtomicFile.
void write_file_atomically(const std::string& path, std::string_view text);

}  // namespace granmix
