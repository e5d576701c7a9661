// The jamming transitions read off a run's states: threshold crossings of the network
// fractions on the unloading branch, interpolated in nu (nu* of the denser state scaled to the
// crossing); runs of a sweep's table apart.
#include <gtest/gtest.h>

#include <cmath>

#include "granmix/transitions.hpp"

using namespace granmix;
using nlohmann::json;

namespace {
json state(double nu, double nu_star, double fa, double fb) {
  return {{"nu", nu}, {"nu_star", nu_star}, {"network_fraction_A", fa}, {"network_fraction_B", fb},
          {"N_A_total", 100.0}, {"N_B_total", 400.0}, {"seed", 1.0}, {"nu_c", 0.65}};
}
}  // namespace

TEST(Transitions, CrossingsAreInterpolatedInNu) {
  // unloading: the small particles leave the network between 0.72 and 0.70, the large between
  // 0.66 and 0.64 (rows in any order)
  const std::vector<json> rows{state(0.64, 0.50, 0.0, 0.0), state(0.72, 0.70, 0.98, 0.90),
                               state(0.70, 0.62, 0.97, 0.10), state(0.66, 0.58, 0.90, 0.02)};
  const auto t = jamming_transitions(rows, 0.5, 0.5);
  EXPECT_EQ(t.states, 4u);
  // fb: 0.90 at 0.72 -> 0.10 at 0.70: 0.5 at t = 0.5
  EXPECT_NEAR(t.second.nu, 0.71, 1e-12);
  EXPECT_NEAR(t.second.nu_star, 0.70 * 0.71 / 0.72, 1e-12) << "the denser state's network at nu = 0.71";
  EXPECT_TRUE(t.second.note.empty());
  // fa: 0.90 at 0.66 -> 0 at 0.64: t = 0.4/0.9
  EXPECT_NEAR(t.first.nu, 0.66 - 0.02 * 0.4 / 0.9, 1e-12);
  EXPECT_NEAR(t.first.nu_star, 0.58 * t.first.nu / 0.66, 1e-12) << "not interpolated towards nu* = 0";
  // the loosest state with the large network: nu = 0.66, where 2% of the small ones are in it
  EXPECT_DOUBLE_EQ(t.small_jammed_fraction, 0.02);
  // another threshold moves the crossing
  EXPECT_NEAR(jamming_transitions(rows, 0.5, 0.3).second.nu, 0.72 - 0.02 * 0.6 / 0.8, 1e-12);
}

TEST(Transitions, NoCrossingSaysWhy) {
  // the small particles never jam (the second transition does not exist in these states)
  const std::vector<json> rows{state(0.72, 0.70, 0.98, 0.05), state(0.70, 0.62, 0.97, 0.01)};
  const auto t = jamming_transitions(rows);
  EXPECT_TRUE(std::isnan(t.second.nu));
  EXPECT_NE(t.second.note.find("already at the densest state (nu = 0.72)"), std::string::npos) << t.second.note;
  EXPECT_TRUE(std::isnan(t.first.nu));
  EXPECT_NE(t.first.note.find("stayed >= 0.5 down to the loosest state (nu = 0.7"), std::string::npos) << t.first.note;
  EXPECT_NE(threshold_crossing({}, "network_fraction_B", 0.5).note.find("no state has it"), std::string::npos);
}

TEST(Transitions, ASweepTableIsSplitByRun) {
  std::vector<json> rows{state(0.72, 0.70, 0.98, 0.90), state(0.70, 0.62, 0.97, 0.10)};
  json other = state(0.72, 0.70, 0.98, 0.90), other2 = state(0.70, 0.62, 0.97, 0.70);
  other["seed"] = other2["seed"] = 2.0;
  rows.push_back(other);
  rows.push_back(other2);
  const json j = transitions_json(rows);
  ASSERT_EQ(j["runs"].size(), 2u);
  EXPECT_EQ(j["runs"][0]["seed"], 1.0);
  EXPECT_NEAR(j["runs"][0]["phi_j2"].get<double>(), 0.71, 1e-12);
  EXPECT_TRUE(j["runs"][1]["phi_j2"].is_null()) << j.dump();
  EXPECT_TRUE(j["runs"][1].contains("phi_j2_note"));
  EXPECT_EQ(j["runs"][0]["states"], 2);
  EXPECT_EQ(j["runs"][0]["nu_c"], 0.65);
}
