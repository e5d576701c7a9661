#include "granmix/atomic_file.hpp"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace granmix {
namespace {

std::string random_suffix() {
  unsigned char b[9];
  std::size_t got = 0;
  while (got < sizeof b) {
    const ssize_t r = ::getrandom(b + got, sizeof b - got, 0);
    if (r < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("getrandom: ") + std::strerror(errno));
    }
    got += static_cast<std::size_t>(r);
  }
  static const char alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
  std::string s;
  for (unsigned char c : b) s += alphabet[c & 63];
  return s;
}

std::string parent_dir(const std::string& path) {
  const std::filesystem::path p = std::filesystem::path(path).parent_path();
  return p.empty() ? std::string(".") : p.string();
}

}  // namespace

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  if (path_.empty()) throw std::runtime_error("cannot write a file with an empty name");
  struct stat st{};
  if (::lstat(path_.c_str(), &st) == 0) {
    if (S_ISLNK(st.st_mode))
      throw std::runtime_error("cannot write " + path_ +
                               ": it is a symbolic link (refusing to replace it; remove it or write to its target)");
    if (S_ISDIR(st.st_mode)) throw std::runtime_error("cannot write " + path_ + ": it is a directory");
  }
  // O_EXCL makes open() fail on anything already there, a symlink included; a fresh random
  // name per attempt makes a collision (another writer, or a name planted by someone else)
  // only cost a retry.
  for (int attempt = 0; attempt < 100; ++attempt) {
    tmp_ = path_ + ".tmp." + random_suffix();
    fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
    if (fd_ >= 0) return;
    if (errno != EEXIST && errno != EINTR) {
      const int err = errno;
      tmp_.clear();
      fail("cannot create a temporary file in " + parent_dir(path_), err);
    }
  }
  tmp_.clear();
  fail("cannot create a temporary file in " + parent_dir(path_) + " (100 names taken)", EEXIST);
}

AtomicFile::~AtomicFile() { discard(); }

void AtomicFile::discard() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!done_ && !tmp_.empty()) ::unlink(tmp_.c_str());
  tmp_.clear();
}

void AtomicFile::fail(const std::string& what, int err) {
  discard();
  throw std::runtime_error("cannot write " + path_ + ": " + what + (err ? std::string(": ") + std::strerror(err) : ""));
}

void AtomicFile::write(const void* data, std::size_t n) {
  if (fd_ < 0) throw std::runtime_error("cannot write " + path_ + ": the file is already closed");
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      fail("write failed", errno);
    }
    if (w == 0) fail("write made no progress", EIO);
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

void AtomicFile::commit() {
  if (fd_ < 0) throw std::runtime_error("cannot write " + path_ + ": the file is already closed");
  if (::fsync(fd_) != 0) fail("fsync failed", errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) fail("close failed", errno);
  // The target may have become a symlink since the constructor looked.
  struct stat st{};
  if (::lstat(path_.c_str(), &st) == 0 && S_ISLNK(st.st_mode))
    fail("it is a symbolic link (refusing to replace it; remove it or write to its target)", 0);
  if (::rename(tmp_.c_str(), path_.c_str()) != 0) fail("cannot rename the temporary into place", errno);
  done_ = true;
  tmp_.clear();
  // Make the rename itself durable; the data are already in place, so a failure here is
  // reported but leaves the new file.
  const std::string dir = parent_dir(path_);
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) throw std::runtime_error("cannot write " + path_ + ": cannot open directory " + dir + " to sync it: " + std::strerror(errno));
  const int rc = ::fsync(dfd);
  const int err = errno;
  ::close(dfd);
  if (rc != 0 && err != EINVAL && err != EROFS)  // some file systems cannot sync directories
    throw std::runtime_error("cannot write " + path_ + ": fsync of directory " + dir + " failed: " + std::strerror(err));
}

void write_file_atomically(const std::string& path, std::string_view text) {
  AtomicFile f(path);
  f.write(text);
  f.commit();
}

}  // namespace granmix
