// Static analysis of one packing: rattlers, coordination, moments, volume fractions, fabric,
// stress and the decompositions of sections 4-5 and appendices B-C of Kumar et al. (2016)
// (docs/analysis.md lists every formula and every choice made).
#pragma once
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "granmix/detector.hpp"
#include "granmix/snapshot.hpp"

namespace granmix {

/// Row-major 3x3 tensor (sigma[a][b] = sigma_ab).
using Tensor3 = std::array<std::array<double, 3>, 3>;

struct AnalysisOptions {
  /// Frictionless mechanical stability: a non-rattler needs at least this many contacts.
  int min_contacts = 4;
  /// Linear law only: the spring stiffness k (kg/s^2) for the elastic force f = k delta n and
  /// for p_n, p, in place of the snapshot's. <= 0 means: the snapshot's material (and its law).
  double stiffness = 0.0;
  /// Keep the per-particle arrays (contacts per particle, rattler mask) in the result.
  bool per_particle = true;
};

struct StaticAnalysis {
  // ---- counts (section 4.1-4.3) ----
  std::size_t N = 0;          ///< N^T, all particles
  std::size_t N_A_total = 0;  ///< N_A^T (species 0)
  std::size_t N_B_total = 0;  ///< N_B^T (species != 0)
  std::size_t N_A = 0;        ///< non-rattlers of A
  std::size_t N_B = 0;        ///< non-rattlers of B
  std::size_t N4 = 0;         ///< N_A + N_B
  std::size_t contacts = 0;   ///< contact pairs (each pair once), all particles
  std::size_t contacts4 = 0;  ///< contact pairs between two non-rattlers
  std::size_t M = 0;          ///< contacts summed over particles = 2 * contacts (paper's M)
  std::size_t M4 = 0;         ///< contacts of the non-rattlers with non-rattlers = 2 * contacts4
  double C = 0;               ///< M / N^T
  double C_star = 0;          ///< M4 / N4 (0 when N4 = 0)
  double C_star_A = 0;        ///< mean C_p^* over the non-rattler A (NaN when N_A = 0)
  double C_star_B = 0;        ///< mean C_p^* over the non-rattler B (NaN when N_B = 0)
  double beta = 0;            ///< N_B^T / N^T (Eq. betadefn)

  // ---- radii and moments (section 4.4) ----
  double r_A = 0;             ///< radius of species A (mean over all A; NaN without A)
  double r_B = 0;             ///< radius of species B (mean over all B; NaN without B)
  double size_ratio = 0;      ///< r_B / r_A
  double f_A = 0, f_B = 0;    ///< number fractions among non-rattlers, N_A/N4, N_B/N4
  double mean_r = 0, mean_r2 = 0, mean_r3 = 0;  ///< <r>, <r^2>, <r^3> over non-rattlers (m^n)
  double mean_r_T = 0, mean_r2_T = 0, mean_r3_T = 0;  ///< the same over all particles
  double O1 = 0, O2 = 0;      ///< Eq. o1o2eqn over non-rattlers
  double O1T = 0, O2T = 0;    ///< Eq. o1o2eqnfull over all particles (corrected <r^3>^T)

  // ---- volume fractions (section 4.5) ----
  double volume = 0;          ///< box volume V (m^3)
  double nu = 0;              ///< sum over all particles of (4 pi/3) r^3 / V
  double nu_star = 0;         ///< Eq. volfracexcl, N4 (4 pi/3) <r^3> / V

  // ---- fabric (section 5.1) ----
  double Fv = 0;              ///< Eq. fabriceqtr2: (1/V) sum_{non-rattlers} V_p C_p^*
  double FvT = 0;             ///< Eq. fabriceqtr1: (1/V) sum_{all} V_p C_p
  Tensor3 fabric{};           ///< Eq. fabriceq restricted to non-rattlers (tr = Fv)
  Tensor3 fabric_T{};         ///< Eq. fabriceq, all particles (tr = FvT)
  double g3 = 0;              ///< measured g_3 = Fv / (nu* C*)  (Eq. isofabriceq1)

  // ---- linear compacity (appendix B) ----
  double Omega_A = 0, Omega_B = 0;  ///< Eq. omegaapp at r_A, r_B with <r> over non-rattlers
  double cs_A = 0, cs_B = 0;        ///< Eq. compacapp, Omega C*_species / (4 pi)
  double chi = 0;                   ///< measured cs_B / cs_A (NaN when N_A or N_B is 0)

  // ---- stress (section 5.2), elastic part of the contact law only (linear: f = k delta n) ----
  std::string law;            ///< the contact law used (material.law)
  double stiffness = 0;       ///< k used (kg/s^2; the linear law's)
  Tensor3 sigma{};            ///< Eq. stresseq over all M contacts (Pa)
  double P = 0;               ///< tr(sigma)/3 (Pa)
  std::array<double, 3> P_type{0, 0, 0};  ///< P carried by AA, AB, BB contacts (sum = P)
  double P4 = 0;              ///< pressure of the M4 non-rattler contacts only (Pa)
  double p_n = 0;             ///< Eq. press, 2 r_A P / k (the law's reduced(P, r_A); Hertz: P / k_h)
  double p = 0;               ///< Eq. pressnon, 2 <r> P / k (<r> over non-rattlers)
  double p4 = 0;              ///< 2 <r> P4 / k

  // ---- per contact type: AA (L-L), AB (L-S), BB (S-S); with rattlers and without ----
  std::array<std::size_t, 3> contacts_type{0, 0, 0};   ///< contact pairs of each type, all particles
  std::array<std::size_t, 3> contacts4_type{0, 0, 0};  ///< between two non-rattlers (sum = contacts4)
  std::array<double, 3> P4_type{0, 0, 0};              ///< P4 carried by each type (Pa, sum = P4)
  /// Partial coordination over all particles: C_AA = 2 c_AA / N_A^T (A neighbours of an A),
  /// C_AB = c_AB / N_A^T (B neighbours of an A), C_BA = c_AB / N_B^T, C_BB = 2 c_BB / N_B^T
  /// (NaN without particles of the species); C_AA + C_AB is the mean C_p over A.
  double C_AA = 0, C_AB = 0, C_BA = 0, C_BB = 0;
  /// The same in the network of non-rattlers: 2 c4_AA / N_A, c4_AB / N_A, c4_AB / N_B,
  /// 2 c4_BB / N_B (NaN when N_A or N_B is 0); C_star_AA + C_star_AB = C_star_A.
  double C_star_AA = 0, C_star_AB = 0, C_star_BA = 0, C_star_BB = 0;
  double network_fraction_A = 0;  ///< N_A / N_A^T, large particles in the network (NaN without A)
  double network_fraction_B = 0;  ///< N_B / N_B^T, small particles in the network (NaN without B)

  // ---- decomposition of the pressure over the M4 contacts (Eq. stresseqmodify, app. C) ----
  double mean_l = 0;          ///< <l_c>, centre-to-centre distance (m)
  double mean_delta = 0;      ///< <delta_c> (m)
  double mean_delta2 = 0;     ///< <delta_c^2> (m^2)
  double cov_l_delta = 0;     ///< <l' delta'> = <l delta> - <l><delta> (m^2)
  double term_mean = 0;       ///< <r><l><delta>/<r^3>
  double term_fluct = 0;      ///< <r><l' delta'>/<r^3>
  double mean_Delta = 0;      ///< <Delta_c> = <delta_c>/<r> (Eq. volumefraction)
  double g_p = 0;             ///< Eq. pfinaleqn1, <xi_p phi_p>/<xi_p^3>, phi_p from overlaps
  double b_p = 0;             ///< Eq. pfinaleqn1, <Delta^2>/(<xi^3> <Delta>^2)
  double g_p_contacts = 0;    ///< Eq. g_pdefnbi21 measured with phi_p = C_p^2/<C_p^2>

  // ---- per particle (empty unless AnalysisOptions::per_particle) ----
  std::vector<std::uint32_t> contacts_per_particle;  ///< C_p, all contacts
  std::vector<std::uint32_t> stable_contacts;        ///< C_p^* (0 for rattlers)
  std::vector<std::uint8_t> non_rattler;             ///< 1 = non-rattler
};

/// Pure function of a state and its contacts (from find_contacts: i < j, overlap > 0).
/// Throws std::invalid_argument on a contact index out of range or a non-positive overlap.
StaticAnalysis analyze_static(const Snapshot& s, std::span<const Contact> contacts,
                              const AnalysisOptions& opt = {});

/// Convenience: detects the contacts with `detector` (one of detector_names()) first.
StaticAnalysis analyze_static(const Snapshot& s, const std::string& detector = "hgrid",
                              const AnalysisOptions& opt = {});

/// JSON object with every scalar and tensor field under the field's name (NaN -> null);
/// per-particle arrays only when `per_particle`. P_type also appears as P_AA, P_AB, P_BB, and
/// the per-type arrays as contacts_AA, ..., contacts4_AA, ..., P4_AA, ...
nlohmann::json to_json_object(const StaticAnalysis& a, bool per_particle = false);
/// nlohmann ADL hook (no per-particle arrays).
void to_json(nlohmann::json& j, const StaticAnalysis& a);

}  // namespace granmix
