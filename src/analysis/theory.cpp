// The paper's predictions (include/granmix/theory.hpp; formulas and choices in docs/analysis.md).
#include "granmix/theory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace granmix::theory {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = std::numbers::pi;
}  // namespace

double beta(double n_a, double n_b) { return n_b / (n_a + n_b); }
double nb_over_na(double b) { return b / (1.0 - b); }
double size_ratio(double phi, double n_a, double n_b) { return std::cbrt(phi * n_a / n_b); }
double size_ratio_from_beta(double phi, double b) { return std::cbrt(phi) * std::cbrt((1.0 - b) / b); }
double n_b_for(double phi, double n_a, double ratio) { return phi * n_a / (ratio * ratio * ratio); }
double beta_min(double phi) { return phi / (1.0 + phi); }

Moments bidisperse_moments(double r_a, double r_b, double f_b) {
  const double f_a = 1.0 - f_b;
  return {f_a * r_a + f_b * r_b, f_a * r_a * r_a + f_b * r_b * r_b,
          // docs/analysis.md: Eq. rmomentfull misprints r^2 here; the third moment is r^3.
          f_a * r_a * r_a * r_a + f_b * r_b * r_b * r_b};
}
double O1(const Moments& m) { return m.r1 * m.r2 / m.r3; }
double O2(const Moments& m) { return m.r2 * m.r2 * m.r2 / (m.r3 * m.r3); }
double O1T(double b, double ratio) { return O1(bidisperse_moments(1.0, ratio, b)); }
double O2T(double b, double ratio) { return O2(bidisperse_moments(1.0, ratio, b)); }
double O1T_phi(double b, double phi) {
  const double a = 1.0 - b;
  return (std::pow(a, 2.0 / 3) + std::cbrt(phi) * std::pow(b, 2.0 / 3)) *
         (std::cbrt(a) + std::pow(phi, 2.0 / 3) * std::cbrt(b)) / (1.0 + phi);
}
double O2T_phi(double b, double phi) {
  const double t = std::cbrt(1.0 - b) + std::pow(phi, 2.0 / 3) * std::cbrt(b);
  return t * t * t / ((1.0 + phi) * (1.0 + phi));
}

double nu_c_linear(double b, double bmin, double nu_c0, double nu_c1) {
  return nu_c0 + (nu_c1 - nu_c0) * (b - bmin) / (1.0 - bmin);
}
double fit_nu_c1(std::span<const double> b, std::span<const double> nu_c, double bmin, double nu_c0,
                 double beta_max) {
  if (b.size() != nu_c.size()) throw std::invalid_argument("fit_nu_c1: beta and nu_c differ in length");
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (!(b[i] <= beta_max) || !std::isfinite(nu_c[i])) continue;
    const double s = (b[i] - bmin) / (1.0 - bmin);
    sxy += s * (nu_c[i] - nu_c0);
    sxx += s * s;
  }
  return sxx > 0 ? nu_c0 + sxy / sxx : kNaN;
}
double nu_c2(double nu_c0, double phi) { return nu_c0 * (1.0 + phi); }
double minus_eps_v(double nu, double nu_c) { return std::log(nu / nu_c); }

double Omega(double r, double mean_r) {
  const double q = mean_r / (r + mean_r);
  return 2.0 * kPi * (1.0 - std::sqrt(1.0 - q * q));
}
double linear_compacity(double omega, double coordination) { return omega * coordination / (4.0 * kPi); }
double lambda_exact() { return 3.0 * (1.0 - std::sqrt(3.0) / 2.0); }
double chi_fit(double nu, double nu_c, double ra_over_rb, double lambda) {
  const double x = nu / nu_c;
  const double a = 0.25 * x * x * x * x;
  const double b = 4.5 + a;
  return 1.0 + 0.5 * (1.0 / lambda - 1.0) * (1.0 + std::erf(a * (ra_over_rb - b)));
}
double chi_measured(double omega_a, double c_star_a, double omega_b, double c_star_b) {
  return (omega_b * c_star_b) / (omega_a * c_star_a);
}

double Bidisperse::Omega_a() const { return Omega(r_a, moments().r1); }
double Bidisperse::Omega_b() const { return Omega(r_b, moments().r1); }

double g3(const Bidisperse& b, double chi) {
  const Moments m = b.moments();
  const double wa = b.f_a() / b.Omega_a(), wb = b.f_b * chi / b.Omega_b();
  return (b.r_a * b.r_a * b.r_a * wa + b.r_b * b.r_b * b.r_b * wb) / (m.r3 * (wa + wb));
}
double g_s(const Bidisperse& b, double chi) {
  const Moments m = b.moments();
  const double wa = b.f_a() / b.Omega_a(), wb = b.f_b * chi / b.Omega_b();
  return m.r1 / m.r3 * (b.r_a * b.r_a * wa + b.r_b * b.r_b * wb) / (wa + wb);
}
double g_p(const Bidisperse& b, double chi) {
  const Moments m = b.moments();
  const double oa = b.Omega_a(), ob = b.Omega_b();
  const double wa = b.f_a() / (oa * oa), wb = b.f_b * chi * chi / (ob * ob);
  // Eq. g_pdefnbi2 prints r_B^3; the continuous form Eq. g_pdefnbi21 has r (first power).
  return m.r1 * m.r1 / m.r3 * (b.r_a * wa + b.r_b * wb) / (wa + wb);
}

double fv_predict(double g3v, double nu_star, double c_star) { return g3v * nu_star * c_star; }
double p_predict(double p0, double nu_star, double c_star, double nu_c, double x, double gamma_p) {
  return p0 * nu_star * c_star / nu_c * x * (1.0 - gamma_p * x);
}
double p0_from(double nu_c, double gp, double D) { return nu_c * gp * D / (2.0 * kPi); }
double gamma_p_from(double bp, double gp, double D) { return bp * D / (2.0 * gp); }
double mean_Delta_predict(double D, double nu, double nu_c) { return D * std::log(nu / nu_c); }
double fit_D(std::span<const double> mean_Delta, std::span<const double> nu, std::span<const double> nu_c) {
  if (mean_Delta.size() != nu.size() || nu.size() != nu_c.size())
    throw std::invalid_argument("fit_D: inputs differ in length");
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < nu.size(); ++i) {
    if (!(nu[i] > nu_c[i]) || !std::isfinite(mean_Delta[i])) continue;
    const double x = std::log(nu[i] / nu_c[i]);
    sxy += x * mean_Delta[i];
    sxx += x * x;
  }
  return sxx > 0 ? sxy / sxx : kNaN;
}
double p_from_overlaps(double nu_star, double c_star, double mD, double gp, double bp) {
  return c_star * nu_star / (4.0 * kPi) * mD * (2.0 * gp - bp * mD);
}

double K_predict(double r_a, double mean_r2, double gs, double nu_star, double c_star, double nu_c,
                 double x, double dlnFv_dx, double p0_star, double gamma_p) {
  return 2.0 * r_a * p0_star * gs * nu_star * c_star / (nu_c * std::sqrt(mean_r2)) *
         (1.0 - 2.0 * gamma_p * x + x * (1.0 - gamma_p * x) * dlnFv_dx);
}

std::vector<double> dlnFv_dlnnu(std::span<const double> nu, std::span<const double> Fv) {
  if (nu.size() != Fv.size()) throw std::invalid_argument("dlnFv_dlnnu: nu and Fv differ in length");
  const std::size_t n = nu.size();
  std::vector<double> out(n, kNaN);
  if (n < 2) return out;
  std::vector<std::size_t> ord(n);
  std::iota(ord.begin(), ord.end(), 0);
  std::sort(ord.begin(), ord.end(), [&](std::size_t a, std::size_t b) { return nu[a] < nu[b]; });
  std::vector<double> x(n), y(n);
  for (std::size_t k = 0; k < n; ++k) {
    x[k] = std::log(nu[ord[k]]);
    y[k] = Fv[ord[k]] > 0 ? std::log(Fv[ord[k]]) : kNaN;
  }
  for (std::size_t k = 0; k + 1 < n; ++k)
    if (!(x[k + 1] > x[k])) throw std::invalid_argument("dlnFv_dlnnu: repeated nu");
  std::vector<double> d(n);
  if (n == 2) {
    d[0] = d[1] = (y[1] - y[0]) / (x[1] - x[0]);
  } else {
    for (std::size_t k = 1; k + 1 < n; ++k) {
      const double h1 = x[k] - x[k - 1], h2 = x[k + 1] - x[k];
      d[k] = -h2 / (h1 * (h1 + h2)) * y[k - 1] + (h2 - h1) / (h1 * h2) * y[k] + h1 / (h2 * (h1 + h2)) * y[k + 1];
    }
    {
      const double h1 = x[1] - x[0], h2 = x[2] - x[1];
      d[0] = -(2 * h1 + h2) / (h1 * (h1 + h2)) * y[0] + (h1 + h2) / (h1 * h2) * y[1] - h1 / (h2 * (h1 + h2)) * y[2];
    }
    {
      const std::size_t m = n - 1;
      const double h1 = x[m - 1] - x[m - 2], h2 = x[m] - x[m - 1];
      d[m] = h2 / (h1 * (h1 + h2)) * y[m - 2] - (h1 + h2) / (h1 * h2) * y[m - 1] + (h1 + 2 * h2) / (h2 * (h1 + h2)) * y[m];
    }
  }
  for (std::size_t k = 0; k < n; ++k) out[ord[k]] = d[k];
  return out;
}

}  // namespace granmix::theory
