// Static equilibrium you can trust (docs/equilibrium.md): a Newton solve of the force balance of
// the non-rattlers with SUNDIALS KINSOL and the analytic sparse Jacobian (KLU), used as an
// equilibrium certificate and as a polish. Code: src/equilibrium/kinsol_certificate.cpp.
// SUNDIALS headers stay inside src/equilibrium/ (library granmix_sundials).
#pragma once
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "granmix/certifier.hpp"
#include "granmix/linear_response.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/system.hpp"

namespace granmix {


struct NewtonOptions {
  /// KINSOL stops when max_i |F_i| / <|f_c|> <= ftol (KINSetFuncNormTol, on components:
  /// ftol / sqrt(3) is passed so that the per-particle vector norm satisfies it). Raised to the
  /// rounding floor 10 eps_mach <l> / <delta> when that is larger (packings near jamming).
  double ftol = 1e-11;
  /// KINSetScaledStepTol, in units of the mean overlap <delta>.
  double step_tol = 1e-14;
  /// Largest Newton step, as the rms displacement per coordinate in units of <delta>. KINSOL
  /// bounds the scaled L2 norm of a step and raises any bound below 1 to 1, so this enters as
  /// the unknowns' scale D_u = 1 / (max_step sqrt(n)) with KINSetMaxNewtonStep(1).
  double max_step = 1.0;
  long max_iterations = 50;   ///< KINSetNumMaxIters
  bool line_search = true;    ///< KIN_LINESEARCH (else KIN_NONE, plain Newton)
  /// Linear solver of the Newton steps: "klu" (sparse direct, analytic sparse Jacobian),
  /// "pcg" (matrix-free preconditioned conjugate gradient with analytic J v and a 3x3
  /// block-Jacobi preconditioner; inexact Newton) or "auto": klu up to auto_klu_max_unknowns
  /// unknowns, else pcg (the direct factorisation of a 3D periodic packing fills in: at
  /// N = 1050 klu takes ~2 s, pcg 0.05 s), and klu again if pcg fails and the system has at
  /// most auto_klu_fallback_max_unknowns unknowns.
  std::string linear_solver = "auto";
  long auto_klu_max_unknowns = 1500;
  long auto_klu_fallback_max_unknowns = 30000;
  int pcg_max_iterations = 20000;  ///< per linear solve
  double pcg_eta = 1e-4;           ///< relative accuracy of each PCG solve (KIN_ETACONSTANT)
  /// Fill-reducing ordering of KLU: "amd" (symmetric, the right one for a stiffness matrix)
  /// or "colamd" (KLU's default).
  std::string klu_ordering = "amd";
  /// Add the forces of the contacts with rattlers on the non-rattlers
  /// (ContactNetwork::rattler_load) as fixed external loads, both in residual_before and in
  /// the solved balance (there minus their mean, which the non-rattlers cannot balance with
  /// the translation pinned). Off: the bonds alone (the earlier certificate, under which a state
  /// balanced with its rattler contacts looked unbalanced by about the rattler force).
  bool rattler_loads = true;
};

struct NewtonResult {
  bool converged = false;          ///< KINSOL succeeded and residual_after <= ftol
  int flag = 0;                    ///< KINSOL return flag (KIN_SUCCESS = 0, ...)
  std::string flag_name;           ///< e.g. "KIN_SUCCESS"
  std::string message;             ///< KINSOL's error message, if any
  long iterations = 0;             ///< nonlinear iterations
  long function_evals = 0;
  long jacobian_evals = 0;         ///< Jacobian assemblies (klu) or preconditioner setups (pcg)
  long linear_iterations = 0;      ///< PCG iterations in all (pcg only)
  std::string linear_solver;       ///< "klu" or "pcg", as used
  double residual_before = 0.0;    ///< max |F_i + L_i| / <|f_c|> at u = 0 (L: rattler loads, if on)
  double residual_after = 0.0;     ///< max |F_i + L_i - <L>| / <|f_c|> at the solution (the solved balance)
  double rattler_load = 0.0;       ///< max_i |L_i| / <|f_c|> (0 with rattler_loads off)
  double load_mean = 0.0;          ///< |<L>| / <|f_c|>, the unbalanceable uniform part left out of the solve
  double ftol_used = 0.0;          ///< max(ftol, rounding floor)
  double correction = 0.0;         ///< max_i |u_i - <u>| / <delta>, rigid translation removed
  std::size_t bonds_opened = 0;    ///< bonds whose overlap is negative at the solution
  std::vector<Vec3> u;             ///< displacements (m) per local particle, mean translation removed
  double seconds = 0.0;
};

/// Solves F(u) = 0 for the network's non-rattlers, starting at u = 0, with local particle 0
/// pinned (the three rigid translations). Unknowns are u / <delta>, equations -F / <|f_c|>
/// (the energy gradient), Jacobian H / k (granmix/linear_response.hpp), either assembled in
/// CSC form for KLU or applied matrix-free for PCG, refreshed every iteration
/// (KINSetMaxSetupCalls(1)). The contact set stays fixed during the solve.
NewtonResult solve_force_balance(const ContactNetwork& net, const NewtonOptions& opt = {});

// ---------------------------------------------------------------------------------------------
// Equilibrium certificate

struct CertificateOptions {
  double residual_tol = 1e-6;    ///< pass needs max |F_i| / <|f_c|> of the input below this
  double correction_tol = 1e-3;  ///< pass needs the Newton correction max |u| / <delta> below this
  /// pass needs E_kin / E_pot below this when the state has velocities (< 0 disables)
  double kinetic_tol = 1e-6;
  int min_contacts = 4;          ///< rattler criterion (frictionless: 4)
  std::string detector = "hgrid";
  bool keep_positions = false;   ///< fill Certificate::positions with the Newton-polished state
  NewtonOptions newton;
};

struct Certificate {
  bool passes = false;             ///< converged and every tolerance met
  bool converged = false;          ///< the KINSOL solve converged
  int kinsol_flag = 0;
  std::string kinsol_flag_name;
  long iterations = 0;             ///< Newton iterations
  long linear_iterations = 0;      ///< PCG iterations in all (0 with KLU)
  /// max |F_i| / <|f_c|> of the input over the non-rattlers, elastic forces of all their
  /// contacts (those with rattlers as fixed loads; NewtonOptions::rattler_loads)
  double residual_before = 0.0;
  double residual_after = 0.0;     ///< the solved balance after the Newton solve (NewtonResult::residual_after)
  double correction = 0.0;         ///< max |u| / <delta> (rigid translation removed)
  double newton_ftol = 0.0;        ///< the Newton tolerance used (NewtonResult::ftol_used)
  double mean_overlap = 0.0;       ///< m, <delta> over the non-rattler contacts
  double mean_force = 0.0;         ///< N, <|f_c|> = k <delta>
  double kinetic_ratio = 0.0;      ///< E_kin / E_pot of the input (0 without velocities)
  double rattler_force = 0.0;      ///< largest k delta in a contact with a rattler / <|f_c|>
  double rattler_load = 0.0;       ///< largest summed rattler load on one non-rattler / <|f_c|> (NewtonResult)
  double rattler_load_mean = 0.0;  ///< |<L>| / <|f_c|> (NewtonResult::load_mean)
  std::size_t particles = 0;
  std::size_t non_rattlers = 0;
  std::size_t contacts = 0;        ///< contacts among non-rattlers (each once)
  std::size_t contacts_opened = 0; ///< non-rattler contacts of the input that no longer overlap after the polish
  std::size_t contacts_closed = 0; ///< new overlaps between non-rattlers after the polish
  /// contacts touching a rattler that appeared or vanished (rattlers do not move in the solve;
  /// FIRE leaves their overlaps near zero, so these flicker at any correction)
  std::size_t rattler_contacts_changed = 0;
  double seconds = 0.0;            ///< wall time of the whole certificate
  std::string reason;              ///< empty when it passes, else which check failed
  /// Newton-polished positions, input (snapshot) order, wrapped; rattlers unchanged.
  /// Filled when keep_positions (and the solve converged).
  std::vector<Vec3> positions;

  /// Scalars for Snapshot::attributes / states.csv, keys prefixed with `prefix`.
  std::map<std::string, double> attributes(const std::string& prefix = "eq_") const;
};

/// Certifies a state (positions, radii, species, box, stiffness; velocities for E_kin).
Certificate certify_equilibrium(const Snapshot& s, const CertificateOptions& opt = {});
/// The same for a System (its snapshot; E_kin from System::kinetic_energy, i.e. with the
/// System's possibly scaled masses). Positions are returned in input (id) order.
Certificate certify_equilibrium(const System& sys, const CertificateOptions& opt = {});

/// Writes positions given in input (id) order into the System (wrapped), zeroes the
/// velocities, invalidates the neighbour list and recomputes the forces.
void apply_positions(System& sys, std::span<const Vec3> positions_input_order);

/// The certificate as the runner's hook (RunOptions::certify): certify_equilibrium(s, opt)
/// with keep_positions when the runner asks for the polished state; columns attributes("eq_").
Certifier kinsol_certifier(CertificateOptions opt = {});

/// The certificate's report as `granmix certify` prints it (and the Python module returns it):
/// every field of Certificate but the positions, non-finite numbers as null (docs/format.md).
nlohmann::json certificate_json(const Certificate& c);

}  // namespace granmix
