// granmix transitions through the real binary: the JSON of a states.csv's runs, its errors.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "apps/cli.hpp"

using granmix::testing::CliDir;

TEST(CliTransitions, ReadsEveryRunOfAStatesTable) {
  CliDir d;
  d.write("states.csv",
          "N_B_total,seed,nu,nu_star,network_fraction_A,network_fraction_B,N_A_total\n"
          "400,1,0.72,0.70,0.98,0.9,100\n400,1,0.70,0.62,0.97,0.1,100\n400,1,0.64,0.50,0,0,100\n");
  const auto r = d.run("transitions states.csv --out t.json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["runs"].size(), 1u);
  EXPECT_NEAR(j["runs"][0]["phi_j2"].get<double>(), 0.71, 1e-12);
  EXPECT_NEAR(j["runs"][0]["phi_j2_star"].get<double>(), 0.70 * 0.71 / 0.72, 1e-12);
  EXPECT_NEAR(j["runs"][0]["phi_j1"].get<double>(), 0.70 - 0.06 * 0.47 / 0.97, 1e-12);
  EXPECT_EQ(j, nlohmann::json::parse(std::ifstream(d.file("t.json"))));
  // the threshold is an option
  const auto r3 = d.run("transitions states.csv --threshold-b 0.3");
  ASSERT_EQ(r3.status, 0) << r3.err;
  EXPECT_NEAR(nlohmann::json::parse(r3.out)["runs"][0]["phi_j2"].get<double>(), 0.72 - 0.02 * 0.6 / 0.8, 1e-12);
}

TEST(CliTransitions, BadInputIsNamed) {
  CliDir d;
  auto r = d.run("transitions missing.csv");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("missing.csv: no such file"), std::string::npos) << r.err;
  d.write("other.csv", "a,b\n1,2\n");
  r = d.run("transitions other.csv");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("no column nu"), std::string::npos) << r.err;
  d.write("s.csv", "nu,nu_star,network_fraction_A,network_fraction_B\n0.7,0.6,1,1\n");
  r = d.run("transitions s.csv --threshold-b 2");
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("--threshold-b"), std::string::npos) << r.err;
}
