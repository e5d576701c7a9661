#include <gtest/gtest.h>

#include "granmix/config.hpp"

using namespace granmix;

namespace {
std::string error_of(const std::string& toml, Check check = Check::run) {
  try {
    parse_config(toml, "config", check);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Config, EmptyFileIsThePapersReferenceCase) {
  const RunConfig c = parse_config("");
  EXPECT_EQ(c.mixture.n_a, 1000);
  EXPECT_EQ(c.mixture.n_b, 50);
  EXPECT_DOUBLE_EQ(c.mixture.phi, 0.05);
  EXPECT_DOUBLE_EQ(c.mixture.r_a, 1.5e-3);
  EXPECT_DOUBLE_EQ(c.mixture.size_ratio(), 1.0);
  EXPECT_DOUBLE_EQ(c.material.stiffness, 5e8);
  EXPECT_DOUBLE_EQ(c.material.viscosity, 1.0);
  EXPECT_DOUBLE_EQ(c.material.background_viscosity, 0.1);
  EXPECT_DOUBLE_EQ(c.material.density, 2000.0);
  ASSERT_EQ(c.protocol.nu_states.size(), 6u);
  EXPECT_DOUBLE_EQ(c.protocol.nu_states[0], 0.69);
  EXPECT_DOUBLE_EQ(c.protocol.nu_max, 0.82);
  EXPECT_EQ(c.sweep.n_b, (std::vector<int>{50, 400, 1500, 4000, 22500}));
  // K by the paper's perturbation (agrees with linear response and is faster on the protocol's
  // states, docs/equilibrium.md section 8), the linear-response K beside it
  EXPECT_EQ(c.protocol.bulk_modulus, "perturbation");
  EXPECT_TRUE(c.protocol.bulk_modulus_crosscheck);
  EXPECT_FALSE(c.protocol.accept_polished);
}

TEST(Config, BulkModulusMethodAndPolishAreReadAndValidatedByName) {
  const RunConfig c = parse_config(
      "[protocol]\nbulk_modulus = \"linear\"\nbulk_modulus_crosscheck = false\naccept_polished = true\n");
  EXPECT_EQ(c.protocol.bulk_modulus, "linear");
  EXPECT_FALSE(c.protocol.bulk_modulus_crosscheck);
  EXPECT_TRUE(c.protocol.accept_polished);
  EXPECT_EQ(parse_config("[protocol]\nbulk_modulus = \"perturbation\"\n").protocol.bulk_modulus, "perturbation");
  const std::string e = error_of("[protocol]\nbulk_modulus = \"energy\"\n");
  EXPECT_NE(e.find("protocol.bulk_modulus"), std::string::npos) << e;
  EXPECT_NE(e.find("\"linear\" or \"perturbation\""), std::string::npos) << e;
  EXPECT_NE(error_of("[protocol]\nbulk_modulus = 1\n").find("protocol.bulk_modulus"), std::string::npos);
  EXPECT_NE(error_of("[protocol]\naccept_polished = \"yes\"\n").find("protocol.accept_polished"), std::string::npos);
  EXPECT_NE(error_of("[protocol]\nbulk_modulus_crosscheck = 1\n").find("protocol.bulk_modulus_crosscheck"),
            std::string::npos);
  // a run records them, so a resumed run with another method is refused (config.toml differs)
  const std::string t = to_toml(c);
  EXPECT_NE(t.find("bulk_modulus = \"linear\""), std::string::npos);
  EXPECT_NE(t.find("bulk_modulus_crosscheck = false"), std::string::npos);
  EXPECT_NE(t.find("accept_polished = true"), std::string::npos);
  EXPECT_EQ(to_toml(parse_config(t)), t);
}

TEST(Config, SizeRatioFollowsEqRadiusratio) {
  const RunConfig c = parse_config("[mixture]\nn_b = 22500\n");
  EXPECT_NEAR(c.mixture.size_ratio(), 0.1305, 1e-4);  // spec.md: r_B/r_A down to 0.1305
  EXPECT_NEAR(c.mixture.beta(), 22500.0 / 23500.0, 1e-15);
}

TEST(Config, UnknownKeysAndSectionsAreNamed) {
  EXPECT_NE(error_of("[mixture]\nnb = 3\n").find("mixture.nb"), std::string::npos);
  EXPECT_NE(error_of("[protocoll]\n").find("protocoll"), std::string::npos);
  EXPECT_NE(error_of("[sweep]\nseed = [1]\n").find("sweep.seed"), std::string::npos);
}

TEST(Config, BadValuesAreNamed) {
  EXPECT_NE(error_of("[mixture]\nn_a = \"x\"\n").find("mixture.n_a"), std::string::npos);
  EXPECT_NE(error_of("[mixture]\nn_b = 10\n").find("mixture.n_b"), std::string::npos);  // r_B > r_A
  EXPECT_NE(error_of("[protocol]\nnu_states = [0.9]\n").find("protocol.nu_states"), std::string::npos);
  EXPECT_NE(error_of("[protocol]\nrelax_method = \"newton\"\n").find("protocol.relax_method"), std::string::npos);
  EXPECT_NE(error_of("[protocol]\nmass_scaling = 0.5\n").find("protocol.mass_scaling"), std::string::npos);
  // the grid against the mixture: what `sweep` checks (`run` does not use [sweep])
  EXPECT_NE(error_of("[sweep]\nn_b = [1]\n", Check::sweep).find("sweep.n_b"), std::string::npos);
  EXPECT_NE(error_of("[mixture\n").find("config"), std::string::npos);  // TOML syntax error
}

TEST(Config, CanonicalTomlRoundTrips) {
  const RunConfig a = parse_config("[mixture]\nn_b = 400\nseed = 7\n[protocol]\nnu_states = [0.8, 0.7]\nskin = 0.3\n[sweep]\nseeds = [1, 2]\n");
  const RunConfig b = parse_config(to_toml(a));
  EXPECT_EQ(to_toml(a), to_toml(b));
  EXPECT_EQ(b.mixture.n_b, 400);
  EXPECT_EQ(b.mixture.seed, 7u);
  EXPECT_EQ(b.protocol.nu_states, (std::vector<double>{0.8, 0.7}));
  EXPECT_EQ(b.sweep.seeds, (std::vector<std::uint64_t>{1, 2}));
}
