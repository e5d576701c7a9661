// The p-V curve a run records (pv.csv) and the jamming point nu_c read off its unloading branch.
#pragma once
#include <string>
#include <vector>

#include "granmix/protocol.hpp"

namespace granmix {

/// Samples of the p-V curve (every pv_every_tc) during the protocol.
class PVRecorder final : public Observer {
 public:
  struct Row {
    std::string stage;
    double time, nu, P, p_n, ke, pe, contacts;
  };
  void sample(const System& sys, const std::string& stage, double) override;
  std::vector<Row> rows;
  double r_a = 0;
  /// The header line of pv.csv.
  static const char* header();
  /// The rows as pv.csv lines (no header); rows_csv(a) + rows_csv(b) == rows_csv(a + b), so a
  /// resumed run appends to the lines of its earlier session.
  std::string rows_csv() const;
  /// header() + rows_csv()
  std::string csv() const;
};

/// p_n below which the unloading packing counts as unjammed (the paper: nu_c is where the
/// pressure vanishes on the unloading branch). For a law whose pressure grows as
/// (nu - nu_c)^a (contact_law.hpp, pressure_exponent) the threshold and the fit window apply to
/// y = p_n^{1/a}, which grows linearly, like the mean overlap, for every law (a = 1: y = p_n).
constexpr double kJammingThreshold = 1e-5;

struct JammingPoint {
  double nu_c = 0;      ///< where y first drops below the threshold (NaN: not found)
  double nu_c_fit = 0;  ///< linear fit of y(nu) over 1e-4 < y < 2e-3 at y = 0 (NaN: not found)
  /// Why nu_c (and, after "; ", nu_c_fit) is NaN; empty when both were found.
  std::string note;
};

/// nu_c from the rows of stage "unload" (in recording order), with y = p_n^{1/exponent}: the
/// first sample whose y is below `threshold` after one at or above it, linearly interpolated
/// between the two; and a least-squares line through the samples with 1e-4 < y < 2e-3 (at
/// least 3, positive slope) extrapolated to y = 0.
JammingPoint jamming_point(const std::vector<PVRecorder::Row>& rows, double threshold, double exponent = 1.0);

}  // namespace granmix
