// What a run directory holds and who may write to it: the stored configuration compared key
// by key, the files that mean work was done, the checkpoints read back, the exclusive lock,
// the test hook. The layout is described in run_dir.hpp.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

#include "granmix/run.hpp"
#include "run_dir.hpp"

namespace fs = std::filesystem;

namespace granmix {

std::vector<std::string> config_differences(const RunConfig& stored, const RunConfig& wanted) {
  // key by key through the one declaration of every key; the [sweep] keys do not identify a run
  std::vector<std::string> out;
  for (const auto& k : config_keys()) {
    if (std::string(k.section) == "sweep") continue;
    const std::string a = k.value_text(stored), b = k.value_text(wanted);
    if (a != b) out.push_back(k.full_name() + ": " + a + " -> " + b);
  }
  return out;
}

std::vector<std::string> stored_config_differences(const std::string& dir, const RunConfig& wanted) {
  const fs::path p = fs::path(dir) / "config.toml";
  if (!fs::exists(p)) return {"config.toml: missing (the directory holds run files but no configuration)"};
  try {
    // parsed by this build: keys added since the run was started take their defaults, so a
    // newer binary accepts an older run of the same configuration
    // the stored [sweep] section (defaults, not part of the run) is left out, so that the
    // run's keys alone decide
    std::ifstream in(p);
    std::string line, kept;
    bool in_sweep = false;
    while (std::getline(in, line)) {
      const auto b = line.find_first_not_of(" \t");
      if (b != std::string::npos && line[b] == '[' && line.find('=') == std::string::npos)
        in_sweep = line.compare(b, 7, "[sweep]") == 0;
      if (!in_sweep) kept += line + "\n";
    }
    return config_differences(parse_config(kept, p.string()), wanted);
  } catch (const std::exception& e) {
    return {"config.toml: unreadable by this build (" + std::string(e.what()) + ")"};
  }
}

std::string join_differences(const std::vector<std::string>& d) {
  std::string s;
  for (const auto& x : d) s += (s.empty() ? "" : "; ") + x;
  return s;
}

bool run_has_results(const std::string& dir) {
  const fs::path d(dir);
  for (const char* f : {"states.csv", "run.json", "pv.csv", "checkpoint/prepared.h5", "checkpoint/unloaded.json"})
    if (fs::exists(d / f)) return true;
  std::error_code ec;
  for (const fs::path& sub : {d, d / "checkpoint"})
    for (fs::directory_iterator it(sub, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (name.rfind("state_nu", 0) == 0 || name.rfind("unload_nu", 0) == 0 || name.rfind("beta1_nu", 0) == 0)
        return true;
    }
  return false;
}

bool run_is_finished(const std::string& dir) {
  return fs::exists(fs::path(dir) / "states.csv") && fs::exists(fs::path(dir) / "run.json");
}

std::string utc_stamp() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%dT%H%M%SZ", &tm);
  return buf;
}

std::string move_aside(const std::string& path, const std::string& suffix) {
  std::string to = path + "." + suffix + "-" + utc_stamp();
  for (int k = 2; fs::exists(to); ++k) to = path + "." + suffix + "-" + utc_stamp() + "-" + std::to_string(k);
  fs::rename(path, to);
  return to;
}

DirLock::DirLock(const std::string& dir) : path_((fs::path(dir) / ".lock").string()) {
  // O_CLOEXEC: a sweep's child runs must not inherit (and so keep) the sweep's lock
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot create the lock file " + path_ + ": " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char buf[32] = {};
    const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
    ::close(fd_);
    fd_ = -1;
    if (err != EWOULDBLOCK) throw std::runtime_error("cannot lock " + path_ + ": " + std::strerror(err));
    const std::string pid = n > 0 ? std::string(buf, std::size_t(n)) : "?";
    throw std::runtime_error(dir + " is in use by pid " + pid.substr(0, pid.find('\n')) +
                             " (another granmix run or sweep writes there; wait for it or use another --out)");
  }
  // the pid is only for the message of a second process: the lock holds without it
  const std::string me = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    const ssize_t written = ::pwrite(fd_, me.data(), me.size(), 0);
    (void)written;
  }
}

DirLock::~DirLock() {
  if (fd_ >= 0) ::close(fd_);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string nu_tag(double nu) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(4) << nu;
  return o.str();
}

bool is_number(const nlohmann::json& j, const char* k) {
  auto it = j.find(k);
  return it != j.end() && it->is_number();
}
bool is_number_or_null(const nlohmann::json& j, const char* k) {  // NaN is written as null
  auto it = j.find(k);
  return it != j.end() && (it->is_number() || it->is_null());
}

std::optional<nlohmann::json> read_checkpoint_json(const std::string& path,
                                                   const std::function<std::string(const nlohmann::json&)>& problem) {
  if (!fs::exists(path)) return std::nullopt;
  std::string why;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_text(path));
    why = problem(j);
  } catch (const std::exception& e) {
    why = std::string("not valid JSON: ") + e.what();
  }
  if (why.empty()) return j;
  const std::string aside = move_aside(path, "invalid");
  std::fprintf(stderr, "granmix: warning: %s is not a valid checkpoint (%s); moved to %s, computing it again\n",
               path.c_str(), why.c_str(), aside.c_str());
  return std::nullopt;
}

std::string unloaded_problem(const nlohmann::json& u) {
  if (!u.is_object()) return "not a JSON object";
  for (const char* k : {"nu_c", "nu_c_fit"})
    if (!is_number_or_null(u, k)) return std::string("key ") + k + " is missing or not a number";
  if (!u.contains("steps") || !u["steps"].is_number_integer()) return "key steps is missing or not an integer";
  if (!is_number(u, "dt") || !(u["dt"].get<double>() > 0)) return "key dt is missing or not a positive number";
  return "";
}

bool run_json_ok(const std::string& path) {
  try {
    const nlohmann::json j = nlohmann::json::parse(read_text(path));
    return j.is_object() && j.contains("timings_s") && j["timings_s"].is_object();
  } catch (const std::exception&) {
    return false;
  }
}

void test_hook_after_write(const std::string& path) {
  const char* want = std::getenv("GRANMIX_TEST_KILL_AFTER");
  if (!want || !*want || fs::path(path).filename().string() != want) return;
  // GRANMIX_TEST_KILL_SIGNAL=INT or TERM: that signal instead (an interruption the run reports)
  const char* sig = std::getenv("GRANMIX_TEST_KILL_SIGNAL");
  const std::string s = sig ? sig : "";
  ::raise(s == "INT" ? SIGINT : s == "TERM" ? SIGTERM : SIGKILL);
}

}  // namespace granmix
