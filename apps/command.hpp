// Sub-commands register themselves here (one file per command), as LAMMPS styles do.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "granmix/atomic_file.hpp"  // write_file_atomically for the commands
#include "granmix/detector.hpp"
#include "granmix/threads.hpp"

namespace granmix::cli {

/// setup() adds the sub-command's options and returns the function that runs it.
using Setup = std::function<std::function<void()>(CLI::App&)>;

struct CommandSpec {
  std::string name, help;
  Setup setup;
  int order;
};

std::vector<CommandSpec>& registry();

/// A bad command line found by a command itself (not by the option parser): exits 2 like the
/// parser's usage errors, with the same "granmix: error: " prefix.
struct UsageError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

/// Adds the option `name` that chooses the contact detector into `target`: any name of
/// detector_names() (all of them, listed in the help), so that no command misses one.
inline CLI::Option* add_detector_option(CLI::App& app, const std::string& name, std::string& target) {
  std::string list;
  for (const auto& n : detector_names()) list += (list.empty() ? "" : " | ") + n;
  return app.add_option(name, target, "contact detector: " + list)->check(CLI::IsMember(detector_names()));
}

/// `--threads N` for a command that computes: the threads of the engine (threads.hpp), set as
/// the option is parsed. Without it OMP_NUM_THREADS decides, else every core. The results do not
/// depend on it.
inline CLI::Option* add_threads_option(CLI::App& app) {
  return app
      .add_option_function<int>("--threads", [](const int& n) { set_thread_count(n); },
                                "threads (default: OMP_NUM_THREADS if set, else every core, here " +
                                    std::to_string(core_count()) + "); results do not depend on it")
      ->check(CLI::PositiveNumber);
}

struct Register {
  Register(std::string name, std::string help, Setup setup, int order = 100) {
    registry().push_back({std::move(name), std::move(help), std::move(setup), order});
  }
};

}  // namespace granmix::cli
