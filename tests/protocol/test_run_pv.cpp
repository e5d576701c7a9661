// jamming_point on synthetic p-V rows with a known answer: the threshold crossing is
// interpolated linearly between the two samples around it, the fit is the least-squares line
// through the samples with 1e-4 < p_n < 2e-3 extrapolated to p_n = 0, only stage "unload"
// counts, and a NaN comes with a note saying why.
#include <gtest/gtest.h>

#include <cmath>

#include "granmix/pv_curve.hpp"

using namespace granmix;

namespace {

PVRecorder::Row row(const std::string& stage, double nu, double p_n) { return {stage, 0, nu, 0, p_n, 0, 0, 0}; }

/// p_n = slope (nu - nu_j) above nu_j, 0 below, sampled from nu_hi down to nu_lo every dnu.
std::vector<PVRecorder::Row> unloading(double nu_j, double slope, double nu_hi, double nu_lo, double dnu) {
  std::vector<PVRecorder::Row> rows;
  for (int k = 0;; ++k) {
    const double nu = nu_hi - k * dnu;
    if (nu < nu_lo - 1e-12) break;
    rows.push_back(row("unload", nu, std::max(0.0, slope * (nu - nu_j))));
  }
  return rows;
}

}  // namespace

TEST(JammingPoint, ThresholdCrossingIsInterpolatedBetweenTheSamplesAroundIt) {
  // p_n = 0.5 (nu - 0.65): the threshold 1e-5 is crossed at nu = 0.65 + 2e-5, between the
  // samples at 0.6505 and 0.6500; a linear p_n is interpolated exactly
  const auto rows = unloading(0.65, 0.5, 0.70, 0.64, 0.0005);
  const JammingPoint j = jamming_point(rows, 1e-5);
  EXPECT_NEAR(j.nu_c, 0.65002, 1e-12);
  // every sample with 1e-4 < p_n < 2e-3 lies on the line: the fit lands on nu_j
  EXPECT_NEAR(j.nu_c_fit, 0.65, 1e-9);
  EXPECT_TRUE(j.note.empty()) << j.note;
}

TEST(JammingPoint, TheInterpolationUsesTheTwoSamplesAroundTheCrossing) {
  // two samples straddling the threshold: p_n = 3e-5 at nu = 0.66, 0 at 0.65 -> t = 2/3
  std::vector<PVRecorder::Row> rows{row("unload", 0.67, 1e-3), row("unload", 0.66, 3e-5), row("unload", 0.65, 0.0)};
  EXPECT_NEAR(jamming_point(rows, 1e-5).nu_c, 0.66 - 2.0 / 3.0 * 0.01, 1e-14);
}

TEST(JammingPoint, OnlyTheUnloadingCountsAndTheFirstCrossingWins) {
  // the loading branch crosses the threshold too (upwards) and has samples in the fit window
  // on another line; the unloading re-jams briefly after its first crossing
  std::vector<PVRecorder::Row> rows;
  for (double nu = 0.60; nu < 0.70; nu += 0.001) rows.push_back(row("load", nu, std::max(0.0, 0.1 * (nu - 0.63))));
  auto un = unloading(0.65, 0.5, 0.70, 0.6498, 0.0005);
  rows.insert(rows.end(), un.begin(), un.end());
  rows.push_back(row("unload", 0.6495, 5e-5));  // a rattler-driven bump after the crossing
  rows.push_back(row("unload", 0.6490, 0.0));
  rows.push_back(row("relax 0.8", 0.80, 0.0));
  const JammingPoint j = jamming_point(rows, 1e-5);
  EXPECT_NEAR(j.nu_c, 0.65002, 1e-12);
  EXPECT_NEAR(j.nu_c_fit, 0.65, 1e-9);
}

TEST(JammingPoint, TheFitIsTheLeastSquaresLineThroughTheWindow) {
  // three points in the window off one line: the least-squares line through
  // (0.651, 4e-4), (0.652, 1.0e-3), (0.653, 1.2e-3): slope 4e-1, intercept at nu = 0.65 - 1/30 * 0.001 ...
  std::vector<PVRecorder::Row> rows{row("unload", 0.66, 5e-3), row("unload", 0.653, 1.2e-3), row("unload", 0.652, 1.0e-3),
                                    row("unload", 0.651, 4e-4), row("unload", 0.650, 5e-5), row("unload", 0.649, 0)};
  // b = sum (x - xm)(y - ym) / sum (x - xm)^2 = (-1e-3 * -4e-4 + 1e-3 * 4e-4) / 2e-6 = 0.4; ym = 8.667e-4
  const double b = 0.4, a = 2.6e-3 / 3 - b * 0.652;
  const JammingPoint j = jamming_point(rows, 1e-5);
  EXPECT_NEAR(j.nu_c_fit, -a / b, 1e-12);
  // the threshold crossing: between 0.650 (5e-5) and 0.649 (0): t = 4/5
  EXPECT_NEAR(j.nu_c, 0.650 - 0.8 * 0.001, 1e-14);
}

TEST(JammingPoint, NaNsComeWithTheReason) {
  // never unjams
  auto still = unloading(0.60, 0.5, 0.70, 0.64, 0.001);
  JammingPoint j = jamming_point(still, 1e-5);
  EXPECT_TRUE(std::isnan(j.nu_c));
  EXPECT_NE(j.note.find("stayed >="), std::string::npos) << j.note;
  // already below the threshold at the first unloading sample
  j = jamming_point({row("unload", 0.64, 1e-6), row("unload", 0.63, 0)}, 1e-5);
  EXPECT_TRUE(std::isnan(j.nu_c));
  EXPECT_NE(j.note.find("first unloading sample"), std::string::npos) << j.note;
  EXPECT_NE(j.note.find("nu_c_fit: 0 unloading sample"), std::string::npos) << j.note;
  // no unloading sample at all (an unloading faster than the sampling interval)
  j = jamming_point({row("load", 0.70, 1e-3)}, 1e-5);
  EXPECT_TRUE(std::isnan(j.nu_c));
  EXPECT_TRUE(std::isnan(j.nu_c_fit));
  EXPECT_NE(j.note.find("no sample of the unloading"), std::string::npos) << j.note;
  // a decreasing p_n(nu) in the window gives no fit, and says so
  j = jamming_point({row("unload", 0.653, 2e-4), row("unload", 0.652, 5e-4), row("unload", 0.651, 1e-3),
                     row("unload", 0.650, 0)},
                    1e-5);
  EXPECT_FALSE(std::isnan(j.nu_c));
  EXPECT_TRUE(std::isnan(j.nu_c_fit));
  EXPECT_NE(j.note.find("not positive"), std::string::npos) << j.note;
}
