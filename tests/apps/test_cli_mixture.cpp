// A mixture given by (delta, X_S) through the commands that read a configuration: `config`
// prints the keys given, `lammps-deck --n-b` replaces the size ratio as a sweep point does.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "apps/cli.hpp"

using granmix::testing::CliDir;

TEST(CliMixture, ConfigPrintsTheKeysGivenAndLammpsDeckTakesNbOverTheSizeRatio) {
  CliDir d;
  d.write("m.toml", "[mixture]\nn_a = 100\nsize_ratio = 0.5\nx_s = 0.2\n");
  auto c = d.run("config m.toml");
  ASSERT_EQ(c.status, 0) << c.err;
  EXPECT_NE(c.out.find("[mixture]\nn_a = 100\nsize_ratio = 0.5\nx_s = 0.2\nr_a = "), std::string::npos) << c.out;
  auto deck = d.run("lammps-deck m.toml --out deck");
  ASSERT_EQ(deck.status, 0) << deck.err;
  EXPECT_EQ(nlohmann::json::parse(deck.out)["particles"], 300) << "n_b = 0.25 * 100 / 0.125 = 200";
  deck = d.run("lammps-deck m.toml --out deck2 --n-b 60");
  ASSERT_EQ(deck.status, 0) << deck.err;
  EXPECT_EQ(nlohmann::json::parse(deck.out)["particles"], 160);
  // both ways of one quantity: named, nothing written
  d.write("both.toml", "[mixture]\nn_b = 100\nsize_ratio = 0.5\n");
  auto bad = d.run("lammps-deck both.toml --out deck3");
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.err.find("mixture.n_b and mixture.size_ratio are both given"), std::string::npos) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(d.path / "deck3"));
}
