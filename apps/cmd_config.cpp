// granmix config --list [--markdown]   and   granmix config CONFIG.toml [--sweep]
// The configuration keys as declared once (config_keys()): type, default, range, unit, meaning;
// or a file checked as `run` (or `sweep`) would check it, printed in its canonical form.
#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "command.hpp"
#include "granmix/config.hpp"

namespace granmix::cli {
namespace {

void print_keys(bool markdown) {
  const RunConfig defaults;
  std::vector<std::vector<std::string>> rows{{"key", "type", "default", "range", "unit", "meaning"}};
  for (const auto& k : config_keys())
    rows.push_back({k.full_name(), k.type_name(), k.value_text(defaults), k.range_text(),
                    *k.unit ? k.unit : (markdown ? "" : "-"), k.meaning});
  if (markdown) {
    for (std::size_t r = 0; r < rows.size(); ++r) {
      std::cout << '|';
      for (const auto& cell : rows[r]) {
        const bool code = r > 0 && (&cell == &rows[r][0] || &cell == &rows[r][2]);
        std::string text;
        for (char ch : cell) text += ch == '|' ? std::string("\\|") : std::string(1, ch);  // "max \|F_i\|"
        std::cout << ' ' << (code ? "`" + text + "`" : text) << " |";
      }
      std::cout << '\n';
      if (r == 0) std::cout << "|---|---|---|---|---|---|\n";
    }
    return;
  }
  std::vector<std::size_t> width(rows[0].size(), 0);
  for (const auto& row : rows)
    for (std::size_t i = 0; i + 1 < row.size(); ++i) width[i] = std::max(width[i], row[i].size());
  for (const auto& row : rows) {
    for (std::size_t i = 0; i + 1 < row.size(); ++i) std::cout << row[i] << std::string(width[i] - row[i].size() + 2, ' ');
    std::cout << row.back() << '\n';
  }
}

Register reg("config", "The configuration keys (--list), or a configuration file checked and written in full",
             [](CLI::App& app) {
               struct Options {
                 std::string file;
                 bool list = false, markdown = false, sweep = false;
               };
               auto o = std::make_shared<Options>();
               app.add_option("config", o->file, "TOML configuration to check and print in canonical form");
               app.add_flag("--list", o->list, "every key: type, default, range, unit and meaning");
               app.add_flag("--markdown", o->markdown, "with --list: a Markdown table");
               app.add_flag("--sweep", o->sweep, "check CONFIG as `granmix sweep` does (its [sweep] grid too)");
               return [o] {
                 if (o->list == !o->file.empty())
                   throw UsageError("config: give either --list or a configuration file");
                 if (o->list) return print_keys(o->markdown);
                 std::cout << to_toml(load_config(o->file, o->sweep ? Check::sweep : Check::run));
               };
             },
             42);

}  // namespace
}  // namespace granmix::cli
