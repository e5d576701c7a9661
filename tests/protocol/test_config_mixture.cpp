// Mixtures by (delta, X_S): mixture.size_ratio and mixture.x_s derive n_b = round(phi n_a /
// delta^3) and phi = X_S / (1 - X_S); one way per quantity; the canonical TOML writes the keys
// given; the errors name the keys. Sweeps over any keys: sweep.grid and sweep.points, their
// points (sweep_settings, with_settings), the keys that cannot be swept.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "granmix/config.hpp"
#include "granmix/mixture.hpp"
#include "granmix/run.hpp"

using namespace granmix;

namespace {

std::string error_of(const std::string& toml, Check check = Check::run) {
  try {
    parse_config(toml, "m.toml", check);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_HAS(haystack, needle)                                                              \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "'" << (needle) << "' not in: " \
                                                                  << (haystack)

}  // namespace

TEST(MixtureByDeltaXs, DerivesNbAndPhi) {
  const RunConfig c = parse_config("[mixture]\nn_a = 1000\nsize_ratio = 0.25\nx_s = 0.1\n");
  EXPECT_DOUBLE_EQ(c.mixture.phi, 0.1 / 0.9);
  // phi n_a / delta^3 = 111.11 / 0.015625 = 7111.1
  EXPECT_EQ(c.mixture.n_b, 7111);
  EXPECT_NEAR(c.mixture.size_ratio(), 0.25, 1e-5);
  EXPECT_NE(c.mixture.size_ratio(), 0.25) << "the rounding of n_b moves r_B/r_A";
  EXPECT_DOUBLE_EQ(c.mixture.x_s(), 0.1) << "X_S is exact: the rounding goes into r_B";
  // with phi instead of x_s
  const RunConfig d = parse_config("[mixture]\nn_a = 10\nsize_ratio = 0.3\nphi = 0.05\n");
  EXPECT_EQ(d.mixture.n_b, 19);  // 0.5 / 0.027 = 18.52
  EXPECT_NEAR(d.mixture.size_ratio(), std::cbrt(0.5 / 19.0), 1e-15);
  // with n_b instead of size_ratio: only phi derived
  const RunConfig e = parse_config("[mixture]\nn_a = 100\nn_b = 400\nx_s = 0.5\n");
  EXPECT_DOUBLE_EQ(e.mixture.phi, 1.0);
  EXPECT_EQ(e.mixture.n_b, 400);
  EXPECT_DOUBLE_EQ(e.mixture.size_ratio(), std::cbrt(100.0 / 400.0));
}

TEST(MixtureByDeltaXs, SizeRatioOneNeverGivesRbAboveRa) {
  // phi n_a = 50.4: round gives 50 and r_B/r_A = 1.0027 > 1; the next count, 51, keeps r_B <= r_A
  const RunConfig c = parse_config("[mixture]\nn_a = 1000\nsize_ratio = 1.0\nphi = 0.0504\n");
  EXPECT_EQ(c.mixture.n_b, 51);
  EXPECT_LE(c.mixture.size_ratio(), 1.0);
  // rounding up is kept: 50.6 -> 51
  EXPECT_EQ(parse_config("[mixture]\nn_a = 1000\nsize_ratio = 1.0\nphi = 0.0506\n").mixture.n_b, 51);
}

TEST(MixtureByDeltaXs, TheGasHasTheDerivedRadiiAndVolumes) {
  const RunConfig c = parse_config("[mixture]\nn_a = 20\nsize_ratio = 0.5\nx_s = 0.2\n");
  ASSERT_EQ(c.mixture.n_b, 40);  // phi = 0.25, 0.25 * 20 / 0.125
  const Snapshot s = make_random_gas(c.mixture, c.material, 0.1, 0.0);
  ASSERT_EQ(s.size(), 60u);
  double va = 0, vb = 0;
  int nb = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double v = 4.0 / 3.0 * std::numbers::pi * std::pow(s.radius[i], 3);
    if (s.species[i] == 0) {
      EXPECT_DOUBLE_EQ(s.radius[i], c.mixture.r_a);
      va += v;
    } else {
      EXPECT_NEAR(s.radius[i], 0.5 * c.mixture.r_a, 1e-15);
      vb += v;
      ++nb;
    }
  }
  EXPECT_EQ(nb, 40);
  EXPECT_NEAR(vb / (va + vb), 0.2, 1e-12);
}

TEST(MixtureByDeltaXs, RoundTripsAndEqualsTheSameMixtureByNbPhi) {
  const RunConfig c = parse_config("[mixture]\nn_a = 1000\nsize_ratio = 0.25\nx_s = 0.1\n");
  const std::string t = to_toml(c);
  EXPECT_HAS(t, "\nsize_ratio = 0.25\n");
  EXPECT_HAS(t, "\nx_s = 0.1\n");
  EXPECT_EQ(t.find("\nn_b = "), t.find("\nn_b = [")) << "mixture.n_b is derived, not written:\n" << t;
  EXPECT_EQ(t.find("\nphi = "), std::string::npos) << t;
  const RunConfig back = parse_config(t);
  EXPECT_EQ(to_toml(back), t);
  EXPECT_EQ(back.mixture.n_b, c.mixture.n_b);
  EXPECT_EQ(back.mixture.phi, c.mixture.phi);
  // the same run by (n_b, phi): only the two keys given differ
  RunConfig by_nb = parse_config("[mixture]\nn_a = 1000\nn_b = 7111\n");
  by_nb.mixture.phi = c.mixture.phi;
  EXPECT_EQ(by_nb.mixture.size_ratio(), c.mixture.size_ratio());
  EXPECT_EQ(differing_keys(c, by_nb), (std::vector<std::string>{"mixture.size_ratio", "mixture.x_s"}));
  EXPECT_HAS(to_toml(by_nb), "\nn_b = 7111\n");
  // a mixture by (n_b, phi) writes no size_ratio, x_s
  EXPECT_EQ(to_toml(RunConfig{}).find("size_ratio"), std::string::npos);
}

TEST(MixtureByDeltaXs, ErrorsNameTheKeys) {
  std::string e = error_of("[mixture]\nn_b = 50\nsize_ratio = 0.5\n");
  EXPECT_HAS(e, "mixture.n_b and mixture.size_ratio are both given");
  e = error_of("[mixture]\nphi = 0.1\nx_s = 0.1\n");
  EXPECT_HAS(e, "mixture.phi and mixture.x_s are both given");
  EXPECT_HAS(error_of("[mixture]\nsize_ratio = 1.5\n"), "mixture.size_ratio = 1.5: must be a finite number in (0, 1]");
  EXPECT_HAS(error_of("[mixture]\nsize_ratio = 0\n"), "mixture.size_ratio = 0");
  EXPECT_HAS(error_of("[mixture]\nx_s = 1.0\n"), "mixture.x_s = 1: must be a finite number in [0, 1)");
  e = error_of("[mixture]\nx_s = 0\nsize_ratio = 0.5\n");
  EXPECT_HAS(e, "mixture.x_s = 0: no fines");
  EXPECT_HAS(error_of("[mixture]\nx_s = 0.9999\n"), "mixture.x_s = 0.9999: gives phi");
  // N_B within limits
  e = error_of("[mixture]\nn_a = 1\nsize_ratio = 1\nphi = 0.0001\n");
  EXPECT_HAS(e, "mixture.size_ratio = 1 with mixture.phi = 1e-04 and mixture.n_a = 1 gives n_b = round(phi n_a / size_ratio^3) = 0");
  EXPECT_HAS(e, "at least 1 fine");
  e = error_of("[mixture]\nn_a = 1000\nsize_ratio = 0.001\nx_s = 0.5\n");
  EXPECT_HAS(e, "mixture.size_ratio = 0.001 with mixture.x_s = 0.5");
  EXPECT_HAS(e, "at most 1000000000 particles");
  // the file names itself
  EXPECT_HAS(error_of("[mixture]\nn_b = 50\nsize_ratio = 0.5\n"), "m.toml");
  // a RunConfig built in code must be derived
  RunConfig c;
  c.mixture.given_size_ratio = 0.5;
  EXPECT_THROW(validate_run(c), std::invalid_argument);
  derive_mixture(c);
  EXPECT_EQ(c.mixture.n_b, 400);  // 0.05 * 1000 / 0.125
  EXPECT_NO_THROW(validate_run(c));
}

TEST(SweepOverKeys, TheGridIsTheProductInTheOrderWritten) {
  const RunConfig c = parse_config(
      "[mixture]\nn_a = 1000\n[sweep]\nseeds = [1, 2]\n"
      "grid = { \"mixture.size_ratio\" = [0.5, 0.25], \"mixture.x_s\" = [0.1, 0.2] }\n",
      "g.toml", Check::sweep);
  const auto pts = sweep_settings(c.sweep);
  ASSERT_EQ(pts.size(), 4u);
  EXPECT_EQ(settings_text(pts[0]), "mixture.size_ratio = 0.5, mixture.x_s = 0.1");
  EXPECT_EQ(settings_text(pts[1]), "mixture.size_ratio = 0.5, mixture.x_s = 0.2");
  EXPECT_EQ(settings_text(pts[3]), "mixture.size_ratio = 0.25, mixture.x_s = 0.2");
  EXPECT_EQ(with_settings(c, pts[2]).mixture.n_b, 7111);
  const auto grid = sweep_grid(c, "OUT");
  ASSERT_EQ(grid.size(), 8u);
  EXPECT_EQ(grid[0].dir, "OUT/runs/size_ratio0.5_x_s0.1_seed1");
  EXPECT_EQ(grid[5].dir, "OUT/runs/size_ratio0.25_x_s0.1_seed2");
  EXPECT_EQ(grid[5].n_b, 7111);
  EXPECT_EQ(sweep_point_config(c, grid[5]).mixture.seed, 2u);
  // the sub-table spelling is the same grid; the canonical TOML round-trips it
  const RunConfig d = parse_config(
      "[mixture]\nn_a = 1000\n[sweep]\nseeds = [1, 2]\n[sweep.grid]\nmixture.size_ratio = [0.5, 0.25]\n"
      "mixture.x_s = [0.1, 0.2]\n",
      "g.toml", Check::sweep);
  EXPECT_EQ(d.sweep.grid, c.sweep.grid);
  const std::string t = to_toml(c);
  EXPECT_HAS(t, "grid = { \"mixture.size_ratio\" = [0.5, 0.25], \"mixture.x_s\" = [0.1, 0.2] }\n");
  EXPECT_EQ(t.find("\nn_b = ["), std::string::npos) << "sweep.n_b is not the grid:\n" << t;
  EXPECT_EQ(to_toml(parse_config(t, "t", Check::sweep)), t);
}

TEST(SweepOverKeys, ExplicitPointsAndKeysOfAnyKind) {
  const RunConfig c = parse_config(
      "[sweep]\npoints = [{ \"mixture.n_b\" = 100, \"material.law\" = \"hertz\" },\n"
      "  { \"mixture.size_ratio\" = 0.5, \"protocol.remove_fines_state\" = false }]\n",
      "p.toml", Check::sweep);
  const auto grid = sweep_grid(c, "OUT");
  ASSERT_EQ(grid.size(), 2u);
  EXPECT_EQ(grid[0].dir, "OUT/runs/n_b100_law" + std::string("hertz") + "_seed1");
  const RunConfig p0 = sweep_point_config(c, grid[0]), p1 = sweep_point_config(c, grid[1]);
  EXPECT_EQ(p0.material.law, "hertz");
  EXPECT_EQ(p0.mixture.n_b, 100);
  EXPECT_EQ(p1.mixture.n_b, 400);
  EXPECT_FALSE(p1.protocol.remove_fines_state);
  EXPECT_EQ(p1.material.law, c.material.law);
  EXPECT_EQ(to_toml(parse_config(to_toml(c), "t", Check::sweep)), to_toml(c));
  // a point's way of giving N_B replaces the file's: n_b replaces size_ratio and back
  const RunConfig f = parse_config("[mixture]\nsize_ratio = 0.5\n[sweep]\npoints = [{ \"mixture.n_b\" = 60 }]\n", "f",
                                   Check::sweep);
  EXPECT_EQ(with_settings(f, sweep_settings(f.sweep)[0]).mixture.n_b, 60);
  EXPECT_TRUE(std::isnan(with_settings(f, sweep_settings(f.sweep)[0]).mixture.given_size_ratio));
}

TEST(SweepOverKeys, UnknownAndUnsweepableKeysAreNamed) {
  auto sweep_error = [](const std::string& grid) {
    return error_of("[mixture]\nsize_ratio = 0.5\n[sweep]\n" + grid + "\n", Check::sweep);
  };
  EXPECT_HAS(sweep_error("grid = { \"mixture.nb\" = [1, 2] }"), "sweep.grid: mixture.nb: unknown key");
  EXPECT_HAS(sweep_error("grid = { \"sweep.jobs\" = [1, 2] }"), "sweep.grid: sweep.jobs cannot be swept");
  EXPECT_HAS(sweep_error("grid = { \"mixture.seed\" = [1, 2] }"), "mixture.seed cannot be swept: sweep.seeds");
  EXPECT_HAS(sweep_error("grid = { \"protocol.nu_states\" = [[0.8], [0.7]] }"), "protocol.nu_states cannot be swept");
  EXPECT_HAS(sweep_error("points = [{ \"material.lw\" = \"hertz\" }]"), "sweep.points: point 0: material.lw: unknown key");
  EXPECT_HAS(sweep_error("grid = { \"mixture.x_s\" = [0.1, 0.1] }"), "mixture.x_s: 0.1 is listed twice");
  EXPECT_HAS(sweep_error("grid = { \"mixture.x_s\" = [] }"), "must be a non-empty array");
  EXPECT_HAS(sweep_error("points = [{ \"mixture.x_s\" = 0.1 }, { \"mixture.x_s\" = 0.1 }]"), "point 1 is point 0 again");
  // the values are checked as the key's own, naming the point
  std::string e = sweep_error("grid = { \"mixture.x_s\" = [0.1, 2.0] }");
  EXPECT_HAS(e, "sweep point 1 (mixture.x_s = 2.0)");
  EXPECT_HAS(e, "mixture.x_s = 2: must be a finite number in [0, 1)");
  EXPECT_HAS(sweep_error("grid = { \"material.law\" = [\"linear\", \"hooke\"] }"), "material.law = \"hooke\"");
  EXPECT_HAS(sweep_error("grid = { \"mixture.n_b\" = [1.5] }"), "mixture.n_b");
  // one way per quantity, in the sweep as in the mixture
  EXPECT_HAS(sweep_error("n_b = [50]\ngrid = { \"mixture.x_s\" = [0.1] }"), "sweep.n_b and sweep.grid are both given");
  EXPECT_HAS(sweep_error("grid = { \"mixture.x_s\" = [0.1] }\npoints = [{ \"mixture.x_s\" = 0.2 }]"),
             "sweep.grid and sweep.points are both given");
  EXPECT_HAS(sweep_error("grid = { \"mixture.n_b\" = [50], \"mixture.size_ratio\" = [0.5] }"),
             "mixture.n_b and mixture.size_ratio are both set in one point");
  // a point whose mixture cannot run is named (n_b = 10 < phi n_a = 50)
  e = sweep_error("grid = { \"mixture.n_b\" = [50, 10] }");
  EXPECT_HAS(e, "sweep point 1 (mixture.n_b = 10)");
  EXPECT_HAS(e, "r_B/r_A");
}
