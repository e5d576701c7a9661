// granmix command line: docs/user-guide.md describes every command.
// Exit status: 0 success (and --help, --version); 1 an error while running a command; 2 a usage
// error (unknown command or option, missing or bad argument). Every error is one message on
// stderr after the prefix "granmix: error: ".
#include <algorithm>
#include <cstring>
#include <iostream>

#include "command.hpp"
#include "granmix/version.hpp"

namespace granmix::cli {

std::vector<CommandSpec>& registry() {
  static std::vector<CommandSpec> r;
  return r;
}

namespace {

constexpr int kUsageExit = 2;

int usage_error(const std::string& what, const std::string& help_hint) {
  std::cerr << "granmix: error: " << what << "\n" << help_hint << std::endl;
  return kUsageExit;
}

}  // namespace
}  // namespace granmix::cli

int main(int argc, char** argv) {
  using namespace granmix::cli;
  CLI::App app{"granmix: DEM of bidisperse granular mixtures (Kumar et al., Powder Technology 2016)"};
  app.set_version_flag("--version", std::string(granmix::version()));
  app.require_subcommand(1);
  // every option bound to a variable shows its default in --help (the subcommands inherit this)
  app.option_defaults()->always_capture_default();
  auto& reg = registry();
  std::sort(reg.begin(), reg.end(), [](const CommandSpec& a, const CommandSpec& b) {
    return a.order != b.order ? a.order < b.order : a.name < b.name;
  });
  std::string names;
  for (const auto& c : reg) names += (names.empty() ? "" : ", ") + c.name;
  std::vector<std::pair<CLI::App*, std::function<void()>>> runners;
  for (auto& c : reg) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    runners.emplace_back(sub, c.setup(*sub));
  }
  // the first argument that is not an option is the command: an unknown one is named (CLI11
  // would only say that an argument was not expected)
  for (int i = 1; i < argc; ++i) {
    if (argv[i][0] == '-') continue;
    if (std::none_of(reg.begin(), reg.end(), [&](const CommandSpec& c) { return c.name == argv[i]; }))
      return usage_error(std::string("unknown command '") + argv[i] + "' (commands: " + names + ")",
                         "Run 'granmix --help' for the commands.");
    break;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {  // --help, --help-all, --version
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    const CLI::App* sub = nullptr;
    for (auto& [s, run] : runners)
      if (s->parsed()) sub = s;
    if (!sub && dynamic_cast<const CLI::RequiredError*>(&e))
      return usage_error("no command given (commands: " + names + ")", "Run 'granmix --help' for the commands.");
    const std::string name = sub ? sub->get_name() + ": " : "";
    return usage_error(name + e.what(), sub ? "Run 'granmix " + sub->get_name() + " --help' for its options."
                                            : "Run 'granmix --help' for the commands.");
  }
  try {
    for (auto& [sub, run] : runners)
      if (sub->parsed()) run();
  } catch (const UsageError& e) {
    std::string name;
    for (auto& [sub, run] : runners)
      if (sub->parsed()) name = sub->get_name();
    return usage_error(e.what(), "Run 'granmix " + name + " --help' for its options.");
  } catch (const std::exception& e) {
    std::cerr << "granmix: error: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
