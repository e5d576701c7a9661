// granmix command line: docs/user-guide.md describes every command.
#include <algorithm>
#include <iostream>

#include "command.hpp"
#include "granmix/version.hpp"

namespace granmix::cli {

std::vector<CommandSpec>& registry() {
  static std::vector<CommandSpec> r;
  return r;
}

}  // namespace granmix::cli

int main(int argc, char** argv) {
  using namespace granmix::cli;
  CLI::App app{"granmix: DEM of bidisperse granular mixtures (Kumar et al., Powder Technology 2016)"};
  app.set_version_flag("--version", std::string(granmix::version()));
  app.require_subcommand(1);
  auto& reg = registry();
  std::sort(reg.begin(), reg.end(), [](const CommandSpec& a, const CommandSpec& b) {
    return a.order != b.order ? a.order < b.order : a.name < b.name;
  });
  std::vector<std::pair<CLI::App*, std::function<void()>>> runners;
  for (auto& c : reg) {
    CLI::App* sub = app.add_subcommand(c.name, c.help);
    runners.emplace_back(sub, c.setup(*sub));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (auto& [sub, run] : runners)
      if (sub->parsed()) run();
  } catch (const std::exception& e) {
    std::cerr << "granmix: error: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
