// Every command that reads a snapshot uses the contact law the snapshot records: `modulus` on a
// squeezed simple cubic lattice gives the analytic K of its law (linear or Hertz, the same
// positions), and `step` takes the law's time step.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "apps/cli.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/snapshot.hpp"
#include "support/packing.hpp"

using namespace granmix;
using granmix::testing::CliDir;

namespace {

nlohmann::json last_json_line(const std::string& out) {
  const auto end = out.find_last_not_of('\n');
  const auto start = out.rfind('\n', end);
  return nlohmann::json::parse(out.substr(start == std::string::npos ? 0 : start + 1, end + 1));
}

}  // namespace

TEST(CliLaw, ModulusAndStepUseTheLawTheSnapshotRecords) {
  CliDir d;
  const double squeeze = 0.99;
  Snapshot s = granmix::testing::simple_cubic_lattice(4, squeeze);
  const double r = s.radius[0], a = 2 * r * squeeze, delta = 2 * r - a, v = a * a * a;
  write_snapshot(d.file("linear.h5"), s);
  s.material.law = "hertz";
  s.material.hertz_stiffness = 2e12;
  write_snapshot(d.file("hertz.h5"), s);

  // K' = (z/2) (k_c a^2 + 2 f a) / (9 v) of a Bravais lattice (z = 6, no non-affine part)
  auto lattice_K = [&](double kc, double f) { return 3 * (kc * a * a + 2 * f * a) / (9 * v); };
  const double k = s.material.stiffness, kh = s.material.hertz_stiffness, K = kh * std::sqrt(r / 2);
  const double K_linear = 2 * r / k * lattice_K(k, k * delta);                    // (2 r / k) K'
  const double K_hertz = lattice_K(1.5 * K * std::sqrt(delta), K * std::pow(delta, 1.5)) / kh;  // K' / k_h
  for (const auto& [file, expect] : {std::pair{"linear.h5", K_linear}, std::pair{"hertz.h5", K_hertz}}) {
    const auto res = d.run(std::string("modulus ") + file + " --method linear");
    ASSERT_EQ(res.status, 0) << res.err;
    const double got = last_json_line(res.out).at("K").get<double>();
    EXPECT_NEAR(got / expect - 1, 0, 1e-9) << file << ": K = " << got << ", analytic " << expect;
  }
  EXPECT_GT(std::abs(K_hertz / K_linear - 1), 0.5);  // the two laws give different answers here

  // step: dt = t_c / 50, Hertz t_c at the overlap bound (hertz_max_overlap x r)
  const double m = s.material.density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const double tc_hertz = std::numbers::pi * std::sqrt(0.5 * m / (1.5 * K * std::sqrt(s.material.hertz_max_overlap * r)));
  const double tc_linear = s.material.contact_duration(0.5 * m);
  for (const auto& [file, tc] : {std::pair{"linear.h5", tc_linear}, std::pair{"hertz.h5", tc_hertz}}) {
    const auto res = d.run(std::string("step ") + file + " --steps 10");
    ASSERT_EQ(res.status, 0) << res.err;
    EXPECT_NEAR(last_json_line(res.out).at("dt").get<double>() / (tc / 50) - 1, 0, 1e-12) << file;
  }
}
