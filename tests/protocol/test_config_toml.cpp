// The canonical config.toml a run records: shortest decimal numbers, and an exact round trip
// (parse(to_toml(c)) == c to the bit; a resumed run compares to_toml texts).
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <random>
#include <string>

#include "granmix/config.hpp"

using namespace granmix;

TEST(ConfigToml, NumbersAreWrittenInTheirShortestForm) {
  const std::string t = to_toml(parse_config("[protocol]\nnu_states = [0.69, 0.8]\n"));
  // 17 significant digits gave phi = 0.050000000000000003
  EXPECT_NE(t.find("\nphi = 0.05\n"), std::string::npos) << t;
  EXPECT_NE(t.find("\nbackground_viscosity = 0.1\n"), std::string::npos) << t;
  EXPECT_NE(t.find("\nnu_states = [0.69, 0.8]\n"), std::string::npos) << t;
  EXPECT_NE(t.find("\nskin = 0.4\n"), std::string::npos) << t;
}

TEST(ConfigToml, RandomValuesRoundTripToTheBit) {
  std::mt19937_64 rng(42);
  auto U = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  auto logU = [&](double lo, double hi) { return std::exp(U(std::log(lo), std::log(hi))); };
  const RunConfig base = parse_config("");
  for (int trial = 0; trial < 500; ++trial) {
    RunConfig c = base;
    c.mixture.phi = U(0.001, 0.3);
    c.mixture.n_b = 1000000;
    c.mixture.r_a = logU(1e-6, 10);
    c.mixture.seed = rng() >> 1;
    c.material.density = logU(1, 1e5);
    c.material.stiffness = logU(1e3, 1e15);
    // underdamped: below 2 sqrt(k m_BB)
    const double mb = c.material.mass(c.mixture.r_a * c.mixture.size_ratio());
    c.material.viscosity = U(0, 0.9) * 2.0 * std::sqrt(c.material.stiffness * mb / 2.0);
    c.material.background_viscosity = logU(1e-12, 1e3);
    c.protocol.nu_init = U(0.01, 0.3);
    c.protocol.nu_0 = U(0.31, 0.6);
    c.protocol.nu_max = U(0.8, 0.9);
    c.protocol.nu_states = {U(0.61, 0.7), U(0.7, 0.8)};
    c.protocol.strain_rate_tc = logU(1e-7, 0.09);
    c.protocol.randomize_tc = U(0, 1e6);
    c.protocol.relax_force_tol = logU(1e-12, 0.1);
    c.protocol.dnu = logU(1e-9, 0.009);
    c.protocol.dt_fraction = U(1e-4, 0.2);
    c.protocol.skin = U(0, 5);
    const std::string t = to_toml(c);
    const RunConfig b = parse_config(t);
    for (auto [x, y] : {std::pair{c.mixture.phi, b.mixture.phi}, {c.mixture.r_a, b.mixture.r_a},
                        {c.material.density, b.material.density}, {c.material.stiffness, b.material.stiffness},
                        {c.material.viscosity, b.material.viscosity},
                        {c.material.background_viscosity, b.material.background_viscosity},
                        {c.protocol.nu_init, b.protocol.nu_init}, {c.protocol.nu_0, b.protocol.nu_0},
                        {c.protocol.nu_max, b.protocol.nu_max}, {c.protocol.nu_states[0], b.protocol.nu_states[0]},
                        {c.protocol.nu_states[1], b.protocol.nu_states[1]},
                        {c.protocol.strain_rate_tc, b.protocol.strain_rate_tc},
                        {c.protocol.randomize_tc, b.protocol.randomize_tc},
                        {c.protocol.relax_force_tol, b.protocol.relax_force_tol}, {c.protocol.dnu, b.protocol.dnu},
                        {c.protocol.dt_fraction, b.protocol.dt_fraction}, {c.protocol.skin, b.protocol.skin}})
      ASSERT_EQ(std::bit_cast<std::uint64_t>(x), std::bit_cast<std::uint64_t>(y)) << t;
    ASSERT_EQ(b.mixture.seed, c.mixture.seed);
    ASSERT_EQ(to_toml(b), t);
  }
}

TEST(ConfigToml, ARunRecordedInTheOlderFormatReadsAsTheSameConfiguration) {
  // config.toml of the paper's defaults as written before the key table (17 digits): a resumed
  // run re-renders it and compares with the new rendering of its configuration
  const std::string old =
      "[mixture]\nn_a = 1000\nn_b = 50\nphi = 0.050000000000000003\nr_a = 0.0015\nseed = 1\n\n[material]\n"
      "density = 2000\nstiffness = 500000000\nviscosity = 1\nbackground_viscosity = 0.10000000000000001\n\n"
      "[protocol]\nnu_init = 0.29999999999999999\nnu_0 = 0.64000000000000001\nnu_max = 0.81999999999999995\n"
      "nu_states = [0.68999999999999995, 0.71999999999999997, 0.75, 0.78000000000000003, 0.80000000000000004, "
      "0.81999999999999995]\nstrain_rate_tc = 0.0001\nprep_rate_tc = 0.001\nrandomize_tc = 200\ngas_speed = 0\n"
      "relax_method = \"fire\"\nrelax_ke_ratio = 1.0000000000000001e-09\nrelax_force_tol = 9.9999999999999995e-07\n"
      "relax_max_tc = 6000\nrelax_prep_tc = 1000\ndnu = 0.00014999999999999999\nmass_scaling = 1\n"
      "dt_fraction = 0.02\ndetector = \"hgrid\"\nskin = 0.40000000000000002\npv_every_tc = 10\n"
      "remove_fines_state = true\nbulk_modulus = \"perturbation\"\nbulk_modulus_crosscheck = true\n"
      "accept_polished = false\n\n[sweep]\nn_b = [50, 400, 1500, 4000, 22500]\nseeds = [1]\njobs = 2\n"
      "order = \"longest-first\"\n";
  EXPECT_EQ(to_toml(parse_config(old)), to_toml(parse_config("")));
}
