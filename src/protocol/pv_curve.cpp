#include "granmix/pv_curve.hpp"

#include <cmath>
#include <sstream>

namespace granmix {

void PVRecorder::sample(const System& sys, const std::string& stage, double) {
  rows.push_back({stage, sys.time, sys.volume_fraction(), sys.pressure(), 0.0, sys.kinetic_energy(),
                  sys.stats().potential, double(sys.stats().contacts)});
  const double P = rows.back().P;
  rows.back().p_n = with_law(sys.contact_law(), [&](const auto& law) { return law.reduced(P, r_a); });
}

const char* PVRecorder::header() { return "stage,time,nu,P,p_n,kinetic_energy,potential_energy,contacts\n"; }

std::string PVRecorder::rows_csv() const {
  std::ostringstream o;
  o.precision(10);
  for (const auto& r : rows)
    o << r.stage << ',' << r.time << ',' << r.nu << ',' << r.P << ',' << r.p_n << ',' << r.ke << ',' << r.pe << ','
      << r.contacts << '\n';
  return o.str();
}

std::string PVRecorder::csv() const { return header() + rows_csv(); }

JammingPoint jamming_point(const std::vector<PVRecorder::Row>& rows, double threshold, double exponent) {
  auto y_of = [exponent](double p_n) { return exponent == 1.0 ? p_n : std::pow(std::max(p_n, 0.0), 1.0 / exponent); };
  double nu_thr = NAN;
  const PVRecorder::Row* prev = nullptr;
  const PVRecorder::Row* first = nullptr;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (const auto& r : rows) {
    if (r.stage != "unload") continue;
    if (!first) first = &r;
    const double y = y_of(r.p_n);
    if (std::isnan(nu_thr) && prev && y_of(prev->p_n) >= threshold && y < threshold) {
      const double t = (y_of(prev->p_n) - threshold) / (y_of(prev->p_n) - y);
      nu_thr = prev->nu + t * (r.nu - prev->nu);
    }
    if (y > 1e-4 && y < 2e-3) { sx += r.nu; sy += y; sxx += r.nu * r.nu; sxy += r.nu * y; ++n; }
    prev = &r;
  }
  double nu_fit = NAN;
  double b = NAN;
  if (n >= 3) {
    b = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    const double a = (sy - b * sx) / n;
    if (b > 0) nu_fit = -a / b;
  }
  JammingPoint out{nu_thr, nu_fit, ""};
  std::ostringstream note;
  note.precision(6);
  if (std::isnan(nu_thr)) {
    if (!first) note << "nu_c: the p-V curve has no sample of the unloading (it is sampled every protocol.pv_every_tc; "
              "lower that or protocol.strain_rate_tc)";
    else if (y_of(first->p_n) < threshold)
      note << "nu_c: p_n^(1/" << exponent << ") = " << y_of(first->p_n) << " < " << threshold << " already at the first unloading sample (nu = "
           << first->nu << "), so no crossing of the threshold was sampled";
    else
      note << "nu_c: p_n^(1/" << exponent << ") stayed >= " << threshold << " at every unloading sample (last p_n = " << prev->p_n
           << " at nu = " << prev->nu << ")";
  }
  if (std::isnan(nu_fit)) {
    if (!note.str().empty()) note << "; ";
    if (n < 3) note << "nu_c_fit: " << n << " unloading sample(s) with 1e-4 < p_n^(1/" << exponent << ") < 2e-3 (need 3)";
    else note << "nu_c_fit: the fitted slope dp_n/dnu = " << b << " is not positive";
  }
  out.note = note.str();
  return out;
}

}  // namespace granmix
