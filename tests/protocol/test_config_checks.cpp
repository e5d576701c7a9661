// What `run` and `sweep` each check (Check::run, Check::sweep): `sweep` needs a [sweep] table
// and checks every run of its grid, `run` only its own mixture; and a run, or the runs a sweep
// runs at once, that cannot fit in memory are refused before anything is allocated.
#include <gtest/gtest.h>

#include <string>

#include "granmix/config.hpp"
#include "granmix/mixture.hpp"

using namespace granmix;

namespace {

#define EXPECT_HAS(haystack, needle)                                                              \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "'" << (needle) << "' not in: " \
                                                                  << (haystack)

}  // namespace

TEST(ConfigChecks, SweepChecksEveryRunOfItsGrid) {
  const std::string grid = "[mixture]\nn_a = 2000\n[sweep]\nn_b = [100, 400]\n";
  // mixture.n_b (default 50) is not used by a sweep: no error for it
  const RunConfig c = parse_config(grid, "s.toml", Check::sweep);
  EXPECT_TRUE(c.has_sweep_section);
  try {
    parse_config("[mixture]\nn_a = 2000\n[sweep]\nn_b = [400, 50]\n", "s.toml", Check::sweep);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_HAS(e.what(), "s.toml: sweep.n_b = 50: gives r_B/r_A");
  }
  // an overdamped fine contact at one grid point is that grid point's error
  try {
    parse_config("[material]\nviscosity = 40\n[sweep]\nn_b = [50, 22500]\n", "s.toml", Check::sweep);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_HAS(e.what(), "material.viscosity = 40");
    EXPECT_HAS(e.what(), "sweep.n_b = 22500");
  }
  EXPECT_NO_THROW(parse_config("[material]\nviscosity = 40\n[sweep]\nn_b = [50, 22500]\n", "r.toml", Check::run));
}

TEST(ConfigChecks, RunChecksOnlyItsOwnMixture) {
  const RunConfig c = parse_config("[mixture]\nn_a = 2000\nn_b = 200\n", "r.toml", Check::keys);
  EXPECT_NO_THROW(validate_run(c));
  EXPECT_THROW(validate_sweep(c), std::invalid_argument);  // no [sweep]; and n_b = 50 of the default grid
}

TEST(ConfigChecks, ASweepNeedsASweepSection) {
  const RunConfig c = parse_config("[mixture]\nn_a = 120\n");
  EXPECT_FALSE(c.has_sweep_section);
  EXPECT_TRUE(parse_config("[sweep]\n").has_sweep_section);
  try {
    parse_config("[mixture]\nn_a = 120\n", "s.toml", Check::sweep);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_HAS(e.what(), "s.toml: [sweep]: missing");
  }
  try {
    parse_config("[sweep]\njobs = 1\n", "s.toml", Check::sweep);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_HAS(e.what(), "s.toml: sweep.n_b: missing");
  }
  // what a sweep writes for its runs has one (and `run` reads it)
  EXPECT_TRUE(parse_config(to_toml(c)).has_sweep_section);
}

TEST(ConfigChecks, CheckKeysChecksOnlySingleKeys) {
  EXPECT_NO_THROW(parse_config("[mixture]\nn_b = 1\n", "k.toml", Check::keys));
  EXPECT_THROW(parse_config("[mixture]\nn_b = 0\n", "k.toml", Check::keys), std::invalid_argument);
}

TEST(ConfigMemory, ARunThatCannotFitIsRefusedNamingItsSize) {
  // n_a = 1e8 ended in a bare std::bad_alloc
  RunConfig c = parse_config("[mixture]\nn_a = 100000000\nn_b = 5000000\n");
  const MemoryLimit sixteen_gb{16ull << 30, "physical memory"};
  try {
    check_memory(c, Check::run, sixteen_gb);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_HAS(e.what(), "105000000 particles need about ");
    EXPECT_HAS(e.what(), " GB of memory, more than the 17.2 GB of physical memory");
  }
  c.mixture.n_a = 1000;
  c.mixture.n_b = 50;
  EXPECT_NO_THROW(check_memory(c, Check::run, sixteen_gb));
  EXPECT_GT(available_memory().bytes, 0u);
}

TEST(ConfigMemory, ASweepCountsTheRunsItRunsAtOnce) {
  RunConfig c = parse_config("[mixture]\nn_a = 2000000\n[sweep]\nn_b = [100000, 1000000, 2000000, 3000000]\njobs = 2\n",
                             "s.toml", Check::sweep);
  const std::uint64_t one = estimated_run_bytes(MixtureConfig{.n_a = 2000000, .n_b = 3000000});
  const std::uint64_t two = one + estimated_run_bytes(MixtureConfig{.n_a = 2000000, .n_b = 2000000});
  EXPECT_NO_THROW(check_memory(c, Check::sweep, {two, "m"}));
  EXPECT_THROW(check_memory(c, Check::sweep, {two - 1, "m"}), std::invalid_argument);
  c.sweep.jobs = 1;
  EXPECT_NO_THROW(check_memory(c, Check::sweep, {one, "m"}));
  try {
    c.sweep.jobs = 2;
    check_memory(c, Check::sweep, {one, "m"});
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_HAS(e.what(), "sweep.jobs = 2");
  }
}

TEST(ConfigChecks, AFrictionalRunRefusesTheFrictionlessMethods) {
  const std::string f = "[material]\nfriction = 0.1\n[protocol]\n";
  EXPECT_NO_THROW(parse_config(f + "relax_method = \"damped\"\n", "f.toml", Check::run));
  const std::pair<const char*, const char*> bad[] = {
      {"", "protocol.relax_method = \"damped\""},  // the default, FIRE
      {"relax_method = \"damped\"\nbulk_modulus = \"linear\"\n", "protocol.bulk_modulus = \"perturbation\""},
      {"relax_method = \"damped\"\naccept_polished = true\n", "protocol.accept_polished"},
  };
  for (const auto& [extra, text] : bad) {
    try {
      parse_config(f + extra, "f.toml", Check::run);
      ADD_FAILURE() << "no error for: " << extra;
    } catch (const std::invalid_argument& e) {
      EXPECT_HAS(e.what(), "material.friction = 0.1");
      EXPECT_HAS(e.what(), text);
    }
  }
  // frictionless: FIRE and the linear K as before
  EXPECT_NO_THROW(parse_config("[protocol]\nbulk_modulus = \"linear\"\n", "f.toml", Check::run));
}

TEST(ConfigChecks, APresetSetsItsShortcutsAndAKeyBesideItWins) {
  const RunConfig paper = parse_config("", "p.toml", Check::run);
  EXPECT_EQ(paper.protocol.preset, "paper");
  EXPECT_EQ(paper.protocol.dt_fraction, 0.02);
  const RunConfig fast = parse_config("[protocol]\npreset = \"fast\"\n", "p.toml", Check::run);
  EXPECT_EQ(fast.protocol.dt_fraction, 0.1);
  EXPECT_EQ(fast.protocol.relax_force_tol, 1e-4);
  EXPECT_EQ(fast.protocol.strain_rate_tc, 1e-4);
  const RunConfig draft = parse_config("[protocol]\npreset = \"draft\"\n", "p.toml", Check::run);
  EXPECT_EQ(draft.protocol.strain_rate_tc, 4e-4);
  // a key given beside the preset wins, wherever it is written
  const RunConfig mixed = parse_config("[protocol]\ndt_fraction = 0.05\npreset = \"fast\"\n", "p.toml", Check::run);
  EXPECT_EQ(mixed.protocol.dt_fraction, 0.05);
  EXPECT_EQ(mixed.protocol.relax_force_tol, 1e-4);
  // the stored configuration reads back to the same settings
  const RunConfig again = parse_config(to_toml(mixed), "p.toml", Check::run);
  EXPECT_EQ(again.protocol.preset, "fast");
  EXPECT_EQ(again.protocol.dt_fraction, 0.05);
  EXPECT_EQ(again.protocol.relax_force_tol, 1e-4);
  try {
    parse_config("[protocol]\npreset = \"quick\"\n", "p.toml", Check::run);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_HAS(e.what(), "protocol.preset");
    EXPECT_HAS(e.what(), "quick");
  }
  try {
    parse_config("[sweep]\npoints = [{ \"protocol.preset\" = \"fast\" }]\n", "s.toml", Check::sweep);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_HAS(e.what(), "protocol.preset cannot be swept");
  }
}
