// Every key's range, checked on the value as written (integers in 64 bits before narrowing,
// numbers finite and bounded), with an error naming the key, the value and the range.
// These tests use only parse_config, as the code before the key table had it.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "granmix/config.hpp"

using namespace granmix;

namespace {

std::string error_of(const std::string& toml) {
  try {
    parse_config(toml);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_HAS(haystack, needle)                                                              \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "'" << (needle) << "' not in: " \
                                                                  << (haystack)

/// [section] key = value
std::string one(const std::string& key, const std::string& value) {
  const auto dot = key.find('.');
  return "[" + key.substr(0, dot) + "]\n" + key.substr(dot + 1) + " = " + value + "\n";
}

// Every floating-point key of the configuration (the table test checks this list is complete).
const std::vector<std::string> kNumberKeys{
    "mixture.phi",          "mixture.size_ratio",    "mixture.x_s",            "mixture.r_a",           "material.density",       "material.stiffness",
    "material.viscosity",   "material.background_viscosity", "protocol.nu_init", "protocol.nu_0",
    "protocol.nu_max",      "protocol.strain_rate_tc", "protocol.prep_rate_tc", "protocol.randomize_tc",
    "protocol.gas_speed",   "protocol.relax_ke_ratio", "protocol.relax_force_tol", "protocol.relax_max_tc",
    "protocol.relax_prep_tc", "protocol.dnu",        "protocol.mass_scaling",  "protocol.dt_fraction",
    "protocol.skin",        "protocol.pv_every_tc"};

}  // namespace

TEST(ConfigRanges, IntegersAreRangeCheckedBeforeNarrowing) {
  // 4294967396 = 2^32 + 100 used to run as n_a = 100
  std::string e = error_of("[mixture]\nn_a = 4294967396\n");
  EXPECT_HAS(e, "mixture.n_a");
  EXPECT_HAS(e, "4294967396");
  EXPECT_HAS(e, "[1, 1000000000]");
  // 2^32 + 50 used to run as the sweep's n_b = 50
  e = error_of("[sweep]\nn_b = [4294967346]\n");
  EXPECT_HAS(e, "sweep.n_b");
  EXPECT_HAS(e, "4294967346");
  e = error_of("[mixture]\nn_b = 4294967346\n");
  EXPECT_HAS(e, "mixture.n_b");
  EXPECT_HAS(e, "4294967346");
  e = error_of("[sweep]\njobs = 4294967298\n");
  EXPECT_HAS(e, "sweep.jobs");
  EXPECT_HAS(e, "4294967298");
  EXPECT_HAS(error_of("[sweep]\njobs = 0\n"), "sweep.jobs");
  EXPECT_HAS(error_of("[sweep]\njobs = 100000\n"), "sweep.jobs");
  EXPECT_HAS(error_of("[mixture]\nseed = -1\n"), "mixture.seed");
  EXPECT_HAS(error_of("[sweep]\nseeds = [1, -2]\n"), "sweep.seeds");
  // the largest TOML integer is a valid seed; one more is a TOML error, named by line
  EXPECT_EQ(parse_config("[mixture]\nseed = 9223372036854775807\n").mixture.seed, 9223372036854775807ull);
  EXPECT_HAS(error_of("[mixture]\nseed = 9223372036854775808\n"), "config");
}

TEST(ConfigRanges, LargeParticleCountsNameTheValueAndTheRange) {
  // 10^12 wrapped to a negative int: "must be >= 1"
  const std::string e = error_of("[mixture]\nn_a = 1000000000000\n");
  EXPECT_HAS(e, "mixture.n_a = 1000000000000");
  EXPECT_HAS(e, "[1, 1000000000]");
  EXPECT_EQ(e.find(">= 1"), std::string::npos) << e;
  // a float where an integer belongs says so
  EXPECT_HAS(error_of("[mixture]\nn_a = 1e8\n"), "must be an integer");
}

TEST(ConfigRanges, TheTotalParticleCountIsBounded) {
  // each in range, the sum beyond the engine's 32-bit indices (and beyond int: n_a + n_b overflowed)
  const std::string e = error_of("[mixture]\nn_a = 600000000\nn_b = 600000000\n");
  EXPECT_HAS(e, "mixture.n_a + mixture.n_b = 1200000000");
  MixtureConfig m;
  m.n_a = 2'000'000'000;
  m.n_b = 2'000'000'000;
  EXPECT_DOUBLE_EQ(m.beta(), 0.5);
}

TEST(ConfigRanges, NonFiniteDurationsAndTolerancesAreRefused) {
  // inf used to skip the stage (randomize, relax at nu_0), never give up relaxing, switch off
  // the stability check (pv_every_tc) or accept every state as relaxed (relax_force_tol)
  for (const char* key : {"protocol.randomize_tc", "protocol.relax_prep_tc", "protocol.relax_max_tc",
                          "protocol.pv_every_tc", "protocol.relax_force_tol", "protocol.relax_ke_ratio"}) {
    for (const char* v : {"inf", "+inf", "-inf", "nan"}) {
      const std::string e = error_of(one(key, v));
      EXPECT_HAS(e, std::string(key) + " = ");
      EXPECT_HAS(e, "finite");
    }
  }
}

TEST(ConfigRanges, EveryNumberHasAFiniteRangeNamedInItsError) {
  for (const auto& key : kNumberKeys) {
    for (const char* v : {"inf", "-inf", "nan", "1e300", "-1e300"}) {
      const std::string e = error_of(one(key, v));
      EXPECT_HAS(e, key);
      EXPECT_HAS(e, "must be a finite number in ");
    }
  }
}

TEST(ConfigRanges, BoundsAreTheDocumentedOnes) {
  EXPECT_HAS(error_of(one("protocol.randomize_tc", "2e6")), "[0, 1e+06] t_c(AA)");
  EXPECT_HAS(error_of(one("protocol.pv_every_tc", "1000")), "[0.1, 100] t_c(AA)");
  EXPECT_HAS(error_of(one("protocol.relax_force_tol", "0.5")), "(0, 0.1]");
  EXPECT_HAS(error_of(one("mixture.r_a", "1e300")), "mixture.r_a = 1e+300: must be a finite number in [1e-06, 10] m");
  EXPECT_HAS(error_of(one("material.density", "0")), "material.density = 0: must be a finite number in [1, 1e+05] kg/m^3");
  // the ends of a closed range are valid
  EXPECT_NO_THROW(parse_config(one("protocol.pv_every_tc", "100")));
  EXPECT_NO_THROW(parse_config(one("protocol.randomize_tc", "0")));
  EXPECT_NO_THROW(parse_config(one("protocol.relax_force_tol", "0.1")));
  // an integer is a number
  EXPECT_EQ(parse_config(one("material.density", "2500")).material.density, 2500.0);
}

TEST(ConfigRanges, MessagesNameTheCauseNotADerivedQuantity) {
  // r_a = 1e300 gave "overdamped contact" (its mass overflows); gas_speed = inf blamed the
  // snapshot's /particles/velocity when the run started
  std::string e = error_of("[mixture]\nr_a = 1e300\n");
  EXPECT_HAS(e, "mixture.r_a");
  EXPECT_EQ(e.find("overdamped"), std::string::npos) << e;
  e = error_of("[protocol]\ngas_speed = inf\n");
  EXPECT_HAS(e, "protocol.gas_speed");
  EXPECT_EQ(e.find("velocity"), std::string::npos) << e;
  // a really overdamped material names the viscosity and the bound
  e = error_of("[material]\nviscosity = 1e6\n");
  EXPECT_HAS(e, "material.viscosity = 1e+06");
  EXPECT_HAS(e, "overdamps");
  EXPECT_HAS(e, "kg/s");
}

TEST(ConfigRanges, StatesMustDifferAtTheFourDecimalsOfTheirTags) {
  // 0.72 and 0.72004 both ran as the state "0.7200": two identical rows
  std::string e = error_of("[protocol]\nnu_states = [0.72, 0.72004]\n");
  EXPECT_HAS(e, "protocol.nu_states");
  EXPECT_HAS(e, "0.72 ");
  EXPECT_HAS(e, "0.72004");
  EXPECT_HAS(e, "4 decimals");
  EXPECT_HAS(error_of("[protocol]\nnu_states = [0.75, 0.8, 0.75]\n"), "0.75 is listed twice");
  EXPECT_NO_THROW(parse_config("[protocol]\nnu_states = [0.72, 0.7201]\n"));
  EXPECT_HAS(error_of("[protocol]\nnu_states = []\n"), "protocol.nu_states: must not be empty");
}

TEST(ConfigRanges, SweepGridEntriesAreDistinct) {
  EXPECT_HAS(error_of("[sweep]\nn_b = [400, 50, 400]\n"), "sweep.n_b: 400 is listed twice");
  EXPECT_HAS(error_of("[sweep]\nseeds = [1, 2, 1]\n"), "sweep.seeds: 1 is listed twice");
  EXPECT_HAS(error_of("[sweep]\nseeds = []\n"), "sweep.seeds: must not be empty");
}

TEST(ConfigRanges, ErrorsNameTheFileAndTheLine) {
  try {
    parse_config("[mixture]\nphi = 0.05\nn_a = 4294967396\n", "my.toml");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_HAS(e.what(), "config: my.toml:3: mixture.n_a = 4294967396");
  }
}
