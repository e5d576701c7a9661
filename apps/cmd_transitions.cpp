// granmix transitions STATES.csv [--threshold-a 0.5] [--threshold-b 0.5] [--out FILE.json]
// The first and second jamming transitions of every run of a states.csv (a run's or a
// sweep's), read off its relaxed states (docs/analysis.md, "Jamming transitions from the
// states"). The JSON is the last line of stdout.
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "granmix/run.hpp"
#include "granmix/transitions.hpp"

namespace granmix::cli {
namespace {
Register reg("transitions", "First and second jamming transitions of the runs of a states.csv", [](CLI::App& app) {
  auto csv = std::make_shared<std::string>();
  auto ta = std::make_shared<double>(0.5);
  auto tb = std::make_shared<double>(0.5);
  auto out = std::make_shared<std::string>();
  app.add_option("states", *csv, "states.csv of a run or of a sweep")->required();
  app.add_option("--threshold-a", *ta, "first transition: where network_fraction_A (N_A / N_A^T) crosses this")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--threshold-b", *tb, "second transition: where network_fraction_B (N_B / N_B^T) crosses this")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--out", *out, "also write the JSON to this file");
  return [=] {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(*csv, ec)) throw std::runtime_error(*csv + ": no such file");
    const auto rows = read_rows_csv(*csv);
    if (rows.empty()) throw std::runtime_error(*csv + ": no rows");
    for (const char* k : {"nu", "nu_star", "network_fraction_A", "network_fraction_B"})
      if (!rows.front().contains(k))
        throw std::runtime_error(*csv + ": no column " + std::string(k) +
                                 " (not a states.csv, or one written before granmix had the network fractions)");
    const nlohmann::json j = transitions_json(rows, *ta, *tb);
    if (!out->empty()) write_file_atomically(*out, j.dump(1) + "\n");
    std::cout << j.dump() << std::endl;
  };
}, 60);
}  // namespace
}  // namespace granmix::cli
