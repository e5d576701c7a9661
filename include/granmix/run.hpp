// The study of one mixture (`granmix run`) and of a grid of mixtures (`granmix sweep`):
// the protocol stages in order, analysis of every relaxed state, bulk modulus by perturbation,
// checkpoints so that an interrupted run resumes without losing finished work.
// Code: src/protocol/run.cpp (one run), sweep.cpp (the grid), predictions.cpp (the paper's
// predictions next to the measurements), with the stages and tables beside them in src/protocol.
#pragma once
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "granmix/certifier.hpp"
#include "granmix/config.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/system.hpp"

namespace granmix {

struct RunOptions {
  bool progress = true;  ///< progress line on stderr when it is a terminal
  std::string label;     ///< shown in the progress line
  /// Equilibrium certificate of a relaxed state, called as certify(state, want_polished)
  /// (the app plugs in the SUNDIALS/KINSOL one, kinsol_certifier() in kinsol_certificate.hpp;
  /// granmix_core stays free of SUNDIALS). Empty: no certificate, and
  /// protocol.accept_polished = true is refused.
  using Certifier = granmix::Certifier;  // granmix/certifier.hpp
  Certifier certify;
  /// A state whose certificate asks to be relaxed further (CertifyResult::relax_further) is
  /// relaxed again by FIRE with a 10x tighter force tolerance (relax_force_tol / 10, then / 100,
  /// ...) and certified again, at most this many times (0: never). The row records eq_attempts
  /// (certificates made) and eq_further_steps (FIRE steps of the further relaxations).
  int relax_further = 2;
  /// Sweep only: start no run, combine the finished runs of the grid into states.csv (partial
  /// results of a sweep that is still running elsewhere, or of a grid only partly computed).
  bool combine_only = false;
  /// Sweep only: a grid slot whose run directory holds results of a different configuration
  /// is moved aside (renamed to DIR.stale-<UTC time>, never deleted) and run again; without
  /// this the sweep stops with an error naming the slots and the differing keys.
  bool rerun_changed = false;
  /// Sweep only: arguments added to every child `granmix run` command line (before its
  /// CONFIG), e.g. an option the sweep command passes through to its runs.
  std::vector<std::string> run_args;
};

/// Runs (or resumes) the protocol for cfg.mixture into `outdir`. Writes outdir/states.csv,
/// outdir/pv.csv, outdir/run.json and one snapshot per relaxed state. Returns the rows.
/// Holds outdir/.lock (DirLock) while it works. A directory with results of another
/// configuration is refused, naming the differing keys; a finished run of this one (every
/// state row valid, states.csv and run.json present) is returned without writing anything.
/// A checkpoint JSON that is not valid (unparsable, keys missing or of the wrong type, a state
/// row of another nu or mixture) is moved aside to FILE.invalid-<time> with a warning and
/// computed again. A start that fails before any work leaves no file behind.
std::vector<nlohmann::json> run_protocol(const RunConfig& cfg, const std::string& outdir, const RunOptions& opt = {});

/// One run of a sweep's grid: its index (0, 1, ...: the points in the order of sweep_settings
/// (n_b in the order of sweep.n_b), and for each point the seeds in the order of sweep.seeds),
/// its mixture and its run directory: OUT/runs/nb<N_B>_seed<SEED> for a grid of sweep.n_b,
/// OUT/runs/<name><value>_..._seed<SEED> (each swept key by its name, sweep_dir_name) otherwise.
struct SweepPoint {
  std::size_t index;
  int n_b;             ///< the run's N_B (given or derived from the point's keys)
  std::uint64_t seed;
  std::string dir;
  SweepSettings settings;  ///< the point's keys (mixture.n_b = N for a grid of sweep.n_b)
  std::size_t particles = 0;  ///< N_A + N_B of the run (the cost order)
};
/// The configuration the sweep gives the run of point p (with_settings and the seed).
RunConfig sweep_point_config(const RunConfig& cfg, const SweepPoint& p);
/// The grid of cfg.sweep with the run directories under outdir.
std::vector<SweepPoint> sweep_grid(const RunConfig& cfg, const std::string& outdir);
/// "finished" (run_is_finished), "partial" (run_has_results) or "todo".
std::string sweep_point_status(const SweepPoint& p);

/// Runs every (n_b, seed) of cfg.sweep as a child process `exe run ...` (cfg.sweep.jobs at a
/// time) under outdir/runs/, skipping finished ones, then writes the combined outdir/states.csv.
/// With opt.progress, one line per running job (run directory, stage, nu, stage ETA) read from
/// the progress.json each child writes in its directory.
void run_sweep(const RunConfig& cfg, const std::string& outdir, const std::string& exe, const RunOptions& opt = {});
/// Runs (or resumes) the one grid point `index` as a child `exe run ...`, the same run a whole
/// sweep would make, and returns its rows; a finished point is not recomputed. Takes no lock on
/// outdir, so the points of a grid can run at the same time (a Slurm job array), from any host
/// that shares outdir; the child holds the lock of the point's directory, so a second process
/// on the same point fails ("in use by pid N") without touching it. Writes nothing outside the
/// point's directory (outdir/states.csv: run_sweep with opt.combine_only). An index outside the
/// grid is std::invalid_argument.
std::vector<nlohmann::json> run_sweep_point(const RunConfig& cfg, const std::string& outdir, const std::string& exe,
                                            std::size_t index, const RunOptions& opt = {});

/// Lines "section.key: STORED -> WANTED" for every key whose value differs between two
/// configurations as this build writes them (to_toml), the [sweep] section left out.
std::vector<std::string> config_differences(const RunConfig& stored, const RunConfig& wanted);
/// config_differences of DIR/config.toml (parsed by this build) and `wanted`; one entry saying
/// so when the file is missing or unreadable.
std::vector<std::string> stored_config_differences(const std::string& dir, const RunConfig& wanted);
/// The differences joined by "; ".
std::string join_differences(const std::vector<std::string>& differences);
/// Whether DIR holds anything a run computed (checkpoints, states, tables); a directory with
/// only config.toml (a start that failed before any work) or a sweep's input.toml and log.txt
/// does not.
bool run_has_results(const std::string& dir);
/// DIR/states.csv and DIR/run.json exist (run.json is written last).
bool run_is_finished(const std::string& dir);
/// Renames `path` to PATH.SUFFIX-<UTC time> (a free name) and returns the new name.
std::string move_aside(const std::string& path, const std::string& suffix);

/// An exclusive, non-blocking lock on a directory: flock of DIR/.lock, which holds the pid of
/// the holder. Throws std::runtime_error "DIR is in use by pid N" when another process holds
/// it. Released when destroyed (or when the process dies); the file stays.
class DirLock {
 public:
  explicit DirLock(const std::string& dir);
  ~DirLock();
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;

 private:
  std::string path_;
  int fd_ = -1;
};

/// Test hook: when the environment variable GRANMIX_TEST_KILL_AFTER equals the file name of
/// `path` (e.g. "prepared.h5", "unloaded.json", "state_nu0.8000.json"), the process sends
/// itself SIGKILL (or SIGINT / SIGTERM with GRANMIX_TEST_KILL_SIGNAL=INT / TERM). The runner calls it right after writing each checkpoint, so that tests can
/// interrupt a run at an exact point instead of after a guessed time.
void test_hook_after_write(const std::string& path);

/// The System a stage of a run integrates for the state `s` (detector and skin of
/// cfg.protocol; the masses of B multiplied by protocol.mass_scaling).
System make_stage_system(const RunConfig& cfg, const Snapshot& s);

/// Writes rows as CSV (union of keys; `first` columns in front) atomically.
void write_rows_csv(const std::string& path, const std::vector<nlohmann::json>& rows,
                    const std::vector<std::string>& first);
/// Reads a CSV written by write_rows_csv back into rows (numbers where they parse).
std::vector<nlohmann::json> read_rows_csv(const std::string& path);

/// Adds the paper's predictions (Eqs. csAcsB1, g_3defnbi2, isofabriceq1, pstarmain, g_sdefnbi2,
/// Bpredict; appendix C's D fit and measured p_0) to the rows of one mixture.
void add_predictions(std::vector<nlohmann::json>& rows);

/// The bulk-modulus columns of a relaxed (static) state, as a run writes them, by
/// cfg.protocol.bulk_modulus (and the other method too with bulk_modulus_crosscheck):
/// K_linear, K_linear_{AA,AB,BB}, K_linear_affine, K_linear_ok, K_linear_seconds (linear
/// response), K_perturbation, K_perturbation_{AA,AB,BB}, K_perturbation_ok,
/// K_perturbation_seconds, K_contacts_changed, relax_perturb_* (the paper's perturbation by
/// cfg.protocol.dnu, relaxed with cfg.protocol.relax_method), and K, K_AA, K_AB, K_BB copied
/// from the method named in K_method. When the linear solve fails, K falls back to the
/// perturbation (K_method says so). The *_seconds are wall times of each method alone.
nlohmann::json bulk_modulus_columns(const RunConfig& cfg, const Snapshot& relaxed);

/// The elastic tensor of a relaxed state by small strain perturbations of the box, each
/// relaxed again by cfg.protocol's relaxation (src/protocol/elastic.cpp): uniaxial compression
/// by `strain` along each axis (C_normal, the block C_ab, a, b <= 3, Pa; K_uniaxial), a
/// volumetric compression by `strain` (K_volumetric), and pure shear e_aa = +strain/2,
/// e_bb = -strain/2 in the planes yz, xz, xy (G_pure_shear, its mean; G_pure_shear_planes);
/// G_pure_shear_uniaxial = (C11+C22+C33 - C12-C13-C23)/6 of C_normal; ok when every relaxation
/// converged; relax_* per step. The box stays orthorhombic, so C44..C66 are not measured.
nlohmann::json elastic_perturbation(const RunConfig& cfg, const Snapshot& relaxed, double strain);

/// `granmix elastic` (and the Python module's elastic): the state (particles, nu, p, P, p_n),
/// by `method` "linear" the linear-response tensor (C, K, G, G_pure_shear, G_simple_shear,
/// anisotropy, zener in Pa; K_reduced, G_reduced; object `linear`: elastic_tensor_json) with the
/// non-affine solve `solver`, by "perturbation" elastic_perturbation at `strain` (0: protocol.dnu
/// / nu; object `perturbation`; K and G_pure_shear at the top from it), "both" both with their
/// relative differences; ok, and message when a method failed. Non-finite numbers are null.
nlohmann::json elastic_report(const RunConfig& cfg, const Snapshot& s, const std::string& method, double strain,
                              const std::string& solver);

/// Columns every states.csv starts with (docs/user-guide.md, "Outputs of a run directory"), in this order.
const std::vector<std::string>& state_columns();

}  // namespace granmix
