// Configuration of `granmix run` and `granmix sweep` (docs/user-guide.md "Configuration").
// Every key has the paper's value as default; unknown keys are errors that name them.
#pragma once
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "granmix/material.hpp"

namespace granmix {

struct MixtureConfig {
  int n_a = 1000;          ///< N_A^T, coarse particles
  int n_b = 50;            ///< N_B^T, fines; r_B follows from phi (Eq. radiusratio)
  double phi = 0.05;       ///< V_B / V_A (Eq. phidefn)
  double r_a = 1.5e-3;     ///< m
  std::uint64_t seed = 1;
  // ---- mixture by (delta, X_S) ----
  /// mixture.size_ratio as given (delta = r_B / r_A, the target), NaN when not given. Given, it
  /// replaces mixture.n_b: n_b = round(phi n_a / delta^3) (derive_mixture), and the actual
  /// size_ratio() differs from it by the rounding of n_b.
  double given_size_ratio = std::numeric_limits<double>::quiet_NaN();
  /// mixture.x_s as given (X_S = V_B / (V_A + V_B)), NaN when not given. Given, it replaces
  /// mixture.phi: phi = X_S / (1 - X_S) (exact: the rounding of n_b goes into r_B, not V_B).
  double given_x_s = std::numeric_limits<double>::quiet_NaN();
  // ---- end mixture by (delta, X_S) ----
  double size_ratio() const;  ///< r_B / r_A = (phi n_a / n_b)^(1/3)
  double beta() const { return double(n_b) / (double(n_a) + double(n_b)); }
  double x_s() const { return phi / (1.0 + phi); }  ///< X_S = V_B / (V_A + V_B) = phi / (1 + phi)
};

struct ProtocolConfig {
  /// A named set of the shortcuts dt_fraction, relax_force_tol and strain_rate_tc, applied
  /// before the file's own keys (which win): "paper" (the defaults), "fast", "draft"
  /// (preset_protocol; docs/accuracy.md gives each one's measured shifts and speed-up).
  std::string preset = "paper";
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
  /// default: the same C*, p and K as damped dynamics at far less cost, docs/validation.md) or "damped" (the paper's damped dynamics at constant volume).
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
  /// paper-scale states it agrees with the linear response and is faster, docs/equilibrium.md
  /// section 8) or "linear" (linear response of the static
  /// contact network, section 4: the better choice near jamming, where the finite step unjams
  /// or rearranges the packing). K_perturbation* / K_linear* hold each method's own values.
  /// When the chosen method fails (the perturbed relaxation does not converge, the linear
  /// solve fails), K is the other one's and K_method says so.
  std::string bulk_modulus = "perturbation";
  /// Also compute the other method's K (its own columns only), as a cross-check (default on:
  /// it costs the linear solve, 0.25-0.9 s per state at N = 1050-5000).
  bool bulk_modulus_crosscheck = true;
  /// Record the linear-response elastic tensor of each state (columns G, G_pure_shear, C11 ..
  /// C66, elastic_*: docs/format.md; docs/equilibrium.md section 4a): six right-hand sides
  /// on the bulk modulus' stiffness matrix (cost: docs/validation.md).
  bool elastic_tensor = true;
  /// Replace each relaxed state by its Newton-polished (KINSOL) state when the solve converged
  /// and no contact between non-rattlers opened or closed (needs SUNDIALS). Off by default: the
  /// polish balances the non-rattlers with the rattlers' contacts left out, so in the full
  /// contact law it is no more static than the relaxed state, and K changes by < 2e-5
  /// (docs/equilibrium.md section 8).
  bool accept_polished = false;
};

/// What a run records beyond its results (docs/user-guide.md "Trajectories").
struct OutputConfig {
  /// Trajectory of the preparation, loading and unloading (trajectory.h5 + trajectory.xdmf in
  /// the run directory), one frame per this many t_c(AA) at the p-V samples; 0 = off.
  double trajectory_every = 0;
};

struct SweepConfig {
  std::vector<int> n_b{50, 400, 1500, 4000, 22500};
  std::vector<std::uint64_t> seeds{1};
  int jobs = 2;  ///< runs in parallel
  /// "longest-first" (best use of the cores when all runs finish) or "shortest-first" (the
  /// most finished runs when time is short).
  std::string order = "longest-first";
  // ---- sweeps over any keys ----
  /// sweep.grid: each swept key ("mixture.x_s") with its values as TOML text ("0.1"), in the
  /// order written; the runs are their product (the last key varying fastest) times the seeds.
  std::vector<std::pair<std::string, std::vector<std::string>>> grid;
  /// sweep.points: an explicit list of points, each its keys with their values (TOML text).
  std::vector<std::vector<std::pair<std::string, std::string>>> points;
  /// The grid is sweep.n_b (and the seeds), as before sweep.grid and sweep.points existed.
  bool n_b_grid() const { return grid.empty() && points.empty(); }
  // ---- end sweeps over any keys ----
};

struct RunConfig {
  MixtureConfig mixture;
  Material material;
  ProtocolConfig protocol;
  OutputConfig output;
  SweepConfig sweep;
  std::string source_text;  ///< the TOML as given
  /// The TOML had a [sweep] table: `granmix sweep` refuses a file without one rather than run
  /// the paper's grid by default.
  bool has_sweep_section = false;
};

/// What parse_config and load_config check beyond the types and ranges of single keys.
enum class Check {
  keys,   ///< only each key's type and range (validate_keys)
  run,    ///< what `granmix run` needs (validate_run); [sweep] keys in range, not checked against the mixture
  sweep,  ///< what `granmix sweep` needs (validate_sweep): a [sweep] table, every run of its grid valid
};

/// Parses TOML text; throws std::invalid_argument naming the origin, the key and the value.
RunConfig parse_config(const std::string& toml_text, const std::string& origin = "config", Check check = Check::run);
/// Reads a regular file (a directory, a missing or unreadable file is an error naming it).
RunConfig load_config(const std::string& path, Check check = Check::run);
/// Canonical TOML of every setting (what a run records): every key of config_keys() in its
/// order, values written by toml++. parse_config(to_toml(c)) reproduces c exactly.
std::string to_toml(const RunConfig& c);

/// Each key in its declared range (config_keys()); throws std::invalid_argument naming it.
void validate_keys(const RunConfig& c);
/// validate_keys and the relations `granmix run` needs between keys of [mixture], [material]
/// and [protocol] (r_B <= r_A, no overdamped contact, nu_init < nu_0 < every state <= nu_max).
void validate_run(const RunConfig& c);
/// validate_keys, a [sweep] table (has_sweep_section), and validate_run of every run of the
/// grid (mixture.n_b and mixture.seed replaced by each grid point's; the file's own are unused).
void validate_sweep(const RunConfig& c);
/// The same as validate_run (the name from before run and sweep were validated apart).
inline void validate(const RunConfig& c) { validate_run(c); }

// ---- mixture by (delta, X_S) ----
/// Sets mixture.phi from mixture.x_s and mixture.n_b = round(phi n_a / size_ratio^3) from
/// mixture.size_ratio when they are given (no-op otherwise). Throws std::invalid_argument when
/// the derived n_b is outside [1, kMaxParticles - n_a], naming the keys. parse_config calls it.
void derive_mixture(RunConfig& c);
// ---- end mixture by (delta, X_S) ----

// ---- sweeps over any keys ----
/// One key of one sweep point: its full name and its value as TOML text ("0.25", "\"hertz\"").
struct SweepSetting {
  std::string key, value;
};
using SweepSettings = std::vector<SweepSetting>;
/// The points of [sweep] without the seeds: the product of sweep.grid, the list sweep.points,
/// or (neither given) {mixture.n_b = each of sweep.n_b}.
std::vector<SweepSettings> sweep_settings(const SweepConfig& s);
/// c with the settings of one point: each key's value replaces the file's (a point's
/// mixture.n_b replaces a mixture.size_ratio of the file and vice versa, as mixture.phi and
/// mixture.x_s do), then derive_mixture. Throws std::invalid_argument naming the key: unknown,
/// not sweepable (a [sweep] key, mixture.seed: sweep.seeds, a list), a value of the wrong type
/// or range, or both ways of one quantity in one point.
RunConfig with_settings(const RunConfig& c, const SweepSettings& s);
/// "mixture.size_ratio = 0.25, mixture.x_s = 0.1"
std::string settings_text(const SweepSettings& s);
// ---- end sweeps over any keys ----

/// The presets of protocol.preset, in order: "paper", "fast", "draft".
const std::vector<std::string>& preset_names();
/// Sets dt_fraction, relax_force_tol and strain_rate_tc of `p` to the preset `name` (and
/// p.preset = name). Throws std::invalid_argument naming the presets for an unknown one.
void preset_protocol(const std::string& name, ProtocolConfig& p);

/// The keys whose values differ between a and b ("protocol.nu_states"), in config_keys() order;
/// with_sweep = false leaves the [sweep] keys out (what identifies one run).
std::vector<std::string> differing_keys(const RunConfig& a, const RunConfig& b, bool with_sweep = true);

/// One configuration key. config_keys() is the one declaration of every key: it drives
/// parse_config, validate_keys, to_toml and `granmix config --list`. The defaults are those
/// of the structs above (RunConfig{}).
struct ConfigKey {
  enum class Type { integer, number, string, boolean, numbers, integers };
  template <class T>
  using Field = T& (*)(RunConfig&);
  using FieldRef = std::variant<Field<int>, Field<std::uint64_t>, Field<double>, Field<std::string>, Field<bool>,
                                Field<std::vector<double>>, Field<std::vector<int>>, Field<std::vector<std::uint64_t>>>;

  const char* section;  ///< "mixture", "material", "protocol" or "sweep"
  const char* name;     ///< "n_a"
  Type type;
  FieldRef field;
  /// number, numbers (each entry): lo <= x <= hi, or lo < x / x < hi when open
  double lo = 0, hi = 0;
  bool lo_open = false, hi_open = false;
  /// integer, integers (each entry): ilo <= x <= ihi, checked in 64 bits before narrowing
  std::int64_t ilo = 0, ihi = 0;
  std::vector<std::string> choices;  ///< string: the allowed values
  std::size_t max_entries = 0;       ///< lists: 1 to max_entries entries, no two equal
  /// number: NaN means "not given" (written by to_toml only when given)
  bool optional = false;
  /// numbers: entries must also differ when written with this many decimals (-1: no rule)
  int distinct_decimals = -1;
  const char* unit;     ///< "m", "kg/s", "t_c(AA)" (contact duration of two coarse spheres), "" for none
  const char* meaning;  ///< one line

  std::string full_name() const { return std::string(section) + "." + name; }
  const char* type_name() const;
  std::string range_text() const;                   ///< "[1, 1000000000]", "(0, 1)", "\"fire\" or \"damped\""
  std::string value_text(const RunConfig& c) const;  ///< the value as to_toml writes it
};
const std::vector<ConfigKey>& config_keys();

/// The engine's limit on N_A + N_B (particle indices are 32-bit).
inline constexpr std::int64_t kMaxParticles = 1'000'000'000;

}  // namespace granmix
