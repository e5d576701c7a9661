// The predictions of Kumar, Magnanimo, Ramaioli & Luding (2016) as pure functions. Every
// function names the paper's equation label; the misprint fixes of docs/analysis.md (**Fix**) are applied and the
// choices made where the paper is ambiguous are listed in docs/analysis.md.
// Dimensionless unless stated; radii may be in any unit (only ratios enter).
#pragma once
#include <cstddef>
#include <span>
#include <vector>

namespace granmix::theory {

// ---------------------------------------------------------------- mixture (section 2)
/// Eq. betadefn: beta = N_B / (N_A + N_B).
double beta(double n_a, double n_b);
/// Eq. NBTratio inverted: N_B / N_A = beta / (1 - beta).
double nb_over_na(double beta);
/// Eq. radiusratio: r_B/r_A = (Phi N_A / N_B)^(1/3).
double size_ratio(double phi, double n_a, double n_b);
/// Eq. radiusratio: r_B/r_A = Phi^(1/3) ((1 - beta)/beta)^(1/3).
double size_ratio_from_beta(double phi, double beta);
/// Eq. phidefn solved for N_B: N_B = Phi N_A (r_A/r_B)^3 (not rounded).
double n_b_for(double phi, double n_a, double size_ratio);
/// beta_min = Phi/(1 + Phi) (docs/analysis.md's fix of the paper's "0.5/1.05"): r_B = r_A.
double beta_min(double phi);

// ---------------------------------------------------------------- moments (section 4.4)
struct Moments {
  double r1, r2, r3;  ///< <r>, <r^2>, <r^3>
};
/// Bidisperse moments <r^n> = f_A r_A^n + f_B r_B^n with f_B = 1 - f_A (Eq. rmomentfull with
/// f_B = beta, third moment as corrected in docs/analysis.md: (1-beta) r_A^3 + beta r_B^3).
Moments bidisperse_moments(double r_a, double r_b, double f_b);
/// Eq. o1o2eqn: O_1 = <r><r^2>/<r^3>.
double O1(const Moments& m);
/// Eq. o1o2eqn: O_2 = <r^2>^3/<r^3>^2.
double O2(const Moments& m);
/// Eq. o1o2eqnfull: O_1^T(beta, r_B/r_A) (all particles).
double O1T(double beta, double size_ratio);
/// Eq. o1o2eqnfull: O_2^T(beta, r_B/r_A).
double O2T(double beta, double size_ratio);
/// Eq. o1o2eqnfull1: O_1^T(beta, Phi), i.e. Eq. o1o2eqnfull with r_B/r_A from Eq. radiusratio.
double O1T_phi(double beta, double phi);
/// Eq. o1o2eqnfull1: O_2^T(beta, Phi).
double O2T_phi(double beta, double phi);

// ---------------------------------------------------------------- jamming (section 4.5)
/// Eq. nuceqn: nu_c = nu_c0 + (nu_c1 - nu_c0) (beta - beta_min)/(1 - beta_min).
double nu_c_linear(double beta, double beta_min, double nu_c0 = 0.646, double nu_c1 = 0.682);
/// Least-squares nu_c1 of Eq. nuceqn for measured (beta_i, nu_c_i) with nu_c0 fixed, using
/// only points with beta_i <= beta_max (the paper fits up to beta = 0.8).
double fit_nu_c1(std::span<const double> beta, std::span<const double> nu_c, double beta_min,
                 double nu_c0 = 0.646, double beta_max = 0.8);
/// Eq. nuceqn1: nu_c2 = nu_c0 (1 + Phi) (= 0.678 for the paper's values).
double nu_c2(double nu_c0 = 0.646, double phi = 0.05);
/// True volumetric strain from jamming, -eps_v = ln(nu/nu_c) (Eq. volumefraction).
double minus_eps_v(double nu, double nu_c);

// ---------------------------------------------------------------- appendix B
/// Eq. omegaapp: space angle covered on a particle of radius r by a neighbour of radius mean_r,
/// Omega = 2 pi (1 - sqrt(1 - (mean_r/(r + mean_r))^2)). Omega(r = mean_r) = 2 pi (1 - sqrt3/2).
double Omega(double r, double mean_r);
/// Eq. compacapp: linear compacity c_s = Omega C / (4 pi) of a particle with C contacts.
double linear_compacity(double omega, double coordination);
/// Lower bound of c_s (appendix B): Lambda = 3 (1 - sqrt(3)/2) = 0.4019; the paper rounds it
/// to 0.4 in Eq. csAcsB1 (kLambdaFit).
double lambda_exact();
inline constexpr double kLambdaFit = 0.4;
/// Eq. csAcsB1: chi = 1 + (1/Lambda - 1)/2 [1 + erf(a (r_A/r_B - b))],
/// a = 0.25 (nu/nu_c)^4, b = 4.5 + a.
double chi_fit(double nu, double nu_c, double ra_over_rb, double lambda = kLambdaFit);
/// Measured chi = c_s(r_B)/c_s(r_A) = Omega_B C*_B / (Omega_A C*_A) (appendix B).
double chi_measured(double omega_a, double c_star_a, double omega_b, double c_star_b);

/// A bidisperse population: radii and number fractions f_A + f_B = 1 (f_B = 1 - f_A).
struct Bidisperse {
  double r_a, r_b, f_b;
  double f_a() const { return 1.0 - f_b; }
  Moments moments() const { return bidisperse_moments(r_a, r_b, f_b); }
  double Omega_a() const;  ///< Eq. omegaapp at r_A with <r> of this population
  double Omega_b() const;  ///< Eq. omegaapp at r_B
};
/// Eq. g_3defnbi2: g_3 = (r_A^3 f_A/Omega_A + r_B^3 f_B chi/Omega_B) /
///                       (<r^3> (f_A/Omega_A + f_B chi/Omega_B)); chi = 1 gives g_3^1.
double g3(const Bidisperse& b, double chi);
/// Eq. g_sdefnbi2: g_s = <r>/<r^3> (r_A^2 f_A/Omega_A + r_B^2 chi f_B/Omega_B) /
///                                 (f_A/Omega_A + chi f_B/Omega_B).
double g_s(const Bidisperse& b, double chi);
/// Eq. g_pdefnbi2 with the misprint r_B^3 -> r_B fixed (Eq. g_pdefnbi21 and dimensions):
/// g_p = <r>^2/<r^3> (r_A f_A/Omega_A^2 + r_B chi^2 f_B/Omega_B^2) /
///                   (f_A/Omega_A^2 + chi^2 f_B/Omega_B^2).
double g_p(const Bidisperse& b, double chi);

// ---------------------------------------------------------------- predictions
/// Eq. isofabriceq1: F_v = g_3 nu* C*.
double fv_predict(double g3, double nu_star, double c_star);
/// Eq. pstarmain: p = p_0 (nu* C*/nu_c) (-eps_v) (1 - gamma_p (-eps_v)); gamma_p = 0 is the
/// paper's "without the second term".
double p_predict(double p0, double nu_star, double c_star, double nu_c, double minus_eps_v,
                 double gamma_p = 0.0);
/// Appendix C, below Eq. pstar: p_0 = nu_c g_p D / (2 pi) (the "measured p_0" of the
/// paper's Fig. p0meas with g_p measured in the state and D the fitted slope).
double p0_from(double nu_c, double g_p, double D);
/// Appendix C, below Eq. pstar: gamma_p = b_p D / (2 g_p).
double gamma_p_from(double b_p, double g_p, double D);
/// Eq. volumefraction: <Delta_c> = D ln(nu/nu_c).
double mean_Delta_predict(double D, double nu, double nu_c);
/// Least-squares slope through the origin of <Delta_c>_i against ln(nu_i/nu_c_i) (appendix C,
/// Fig. Dcalc; the paper finds D = 0.425). Points with nu_i <= nu_c_i are skipped.
double fit_D(std::span<const double> mean_Delta, std::span<const double> nu,
             std::span<const double> nu_c);
/// Eq. stresseqmodify3: p = C* nu*/(4 pi) <Delta_c> (2 g_p - b_p <Delta_c>) (exact for the
/// M4 contacts with C* = M4/N4 counting each contact twice).
double p_from_overlaps(double nu_star, double c_star, double mean_Delta, double g_p, double b_p);

/// Defaults of Eq. Bpredict.
inline constexpr double kP0Star = 0.043;
inline constexpr double kGammaP = 0.2;
/// Eq. Bpredict: K = 2 r_A p0* g_s nu* C* / (nu_c sqrt(<r^2>))
///   [1 - 2 gamma_p x + x (1 - gamma_p x) dlnFv/dx],  x = -eps_v = ln(nu/nu_c).
/// r_a and sqrt(<r^2>) in the same unit (only their ratio enters).
double K_predict(double r_a, double mean_r2, double g_s, double nu_star, double c_star, double nu_c,
                 double minus_eps_v, double dlnFv_dx, double p0_star = kP0Star,
                 double gamma_p = kGammaP);
/// d ln F_v / d(-eps_v) = d ln F_v / d ln nu at every point of a branch (nu_i, Fv_i) sorted or
/// not: second-order finite differences on the non-uniform grid in ln nu (one-sided at ends).
/// Needs at least 2 points with distinct nu; points with Fv <= 0 give NaN.
std::vector<double> dlnFv_dlnnu(std::span<const double> nu, std::span<const double> Fv);

}  // namespace granmix::theory
