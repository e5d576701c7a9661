// Configuration of `granmix run` and `granmix sweep` (contracts.md "Configuration (TOML)").
// Every key has the paper's value as default; unknown keys are errors that name them.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "granmix/material.hpp"

namespace granmix {

struct MixtureConfig {
  int n_a = 1000;          ///< N_A^T, coarse particles
  int n_b = 50;            ///< N_B^T, fines; r_B follows from phi (Eq. radiusratio)
  double phi = 0.05;       ///< V_B / V_A (Eq. phidefn)
  double r_a = 1.5e-3;     ///< m
  std::uint64_t seed = 1;
  double size_ratio() const;  ///< r_B / r_A = (phi n_a / n_b)^(1/3)
  double beta() const { return double(n_b) / double(n_a + n_b); }
};

struct ProtocolConfig {
  double nu_init = 0.3;    ///< random gas
  double nu_0 = 0.64;      ///< end of the preparation compression and of unloading
  double nu_max = 0.82;
  std::vector<double> nu_states{0.69, 0.72, 0.75, 0.78, 0.80, 0.82};
  /// Volumetric strain rate of loading and unloading, in units of 1/t_c(AA):
  /// eps_dot_v * t_c(AA). 1e-4 keeps the inertial number I <= 1e-3 in the dense part.
  double strain_rate_tc = 1e-4;
  /// Rate of the preparation compression of the gas to nu_0 (units of 1/t_c(AA)).
  double prep_rate_tc = 1e-3;
  double randomize_tc = 200;        ///< gas mixing time at nu_init, in t_c(AA)
  double gas_speed = 0.0;           ///< initial rms speed (m/s); 0: sqrt(k/m_A) * r_A * 0.01
  /// Relaxation of the captured states: "fire" (FIRE minimisation of the elastic energy,
  /// default: same C*, p and K as damped dynamics within 0.1% at 30-100x less cost,
  /// docs/validation.md) or "damped" (the paper's damped dynamics at constant volume).
  std::string relax_method = "fire";
  double relax_ke_ratio = 1e-9;     ///< damped: stop when E_kin / E_pot below this ...
  double relax_force_tol = 1e-6;    ///< ... and max |F_i| / <|f_c|> below this (FIRE: this alone)
  double relax_max_tc = 6000;       ///< give up after this time (t_c(AA)); state flagged
  double relax_prep_tc = 1000;      ///< relaxation at nu_0 after the preparation (t_c(AA))
  double dnu = 1.5e-4;              ///< volumetric perturbation for K (paper: d nu ~ 0.00015)
  double mass_scaling = 1.0;        ///< multiply the mass of B in quasi-static stages (1 = off)
  double dt_fraction = 1.0 / 50.0;  ///< dt = dt_fraction * min t_c
  std::string detector = "hgrid";
  double skin = 0.4;                ///< Verlet skin in units of the smallest radius
  double pv_every_tc = 10;          ///< sampling interval of the p-V curve (t_c(AA))
  bool remove_fines_state = true;   ///< also measure K with all B removed (beta -> 1 limit)
  /// Method of the bulk modulus in column K (and K_beta1), named in column K_method:
  /// "perturbation" (the paper's: relax again after a volumetric step dnu; default: on the
  /// paper-scale states it agrees with the linear response to a median 1.4e-3 and is a median
  /// 3.3x faster, docs/equilibrium.md section 8) or "linear" (linear response of the static
  /// contact network, section 4: the better choice near jamming, where the finite step unjams
  /// or rearranges the packing). K_perturbation* / K_linear* hold each method's own values.
  /// When the chosen method fails (the perturbed relaxation does not converge, the linear
  /// solve fails), K is the other one's and K_method says so.
  std::string bulk_modulus = "perturbation";
  /// Also compute the other method's K (its own columns only), as a cross-check (default on:
  /// it costs the linear solve, 0.25-0.9 s per state at N = 1050-5000).
  bool bulk_modulus_crosscheck = true;
  /// Replace each relaxed state by its Newton-polished (KINSOL) state when the solve converged
  /// and no contact between non-rattlers opened or closed (needs SUNDIALS). Off by default: the
  /// polish balances the non-rattlers with the rattlers' contacts left out, so in the full
  /// contact law it is no more static than the relaxed state, and K changes by < 2e-5
  /// (docs/equilibrium.md section 8).
  bool accept_polished = false;
};

struct SweepConfig {
  std::vector<int> n_b{50, 400, 1500, 4000, 22500};
  std::vector<std::uint64_t> seeds{1};
  int jobs = 2;  ///< runs in parallel
  /// "longest-first" (best use of the cores when all runs finish) or "shortest-first" (the
  /// most finished runs when time is short).
  std::string order = "longest-first";
};

struct RunConfig {
  MixtureConfig mixture;
  Material material;
  ProtocolConfig protocol;
  SweepConfig sweep;
  std::string source_text;  ///< the TOML as given
};

/// Parses TOML text; throws std::invalid_argument naming the bad key.
RunConfig parse_config(const std::string& toml_text, const std::string& origin = "config");
RunConfig load_config(const std::string& path);
/// Canonical TOML of every setting (what a run records).
std::string to_toml(const RunConfig& c);
/// Throws std::invalid_argument naming the key when a value is out of range.
void validate(const RunConfig& c);

}  // namespace granmix
