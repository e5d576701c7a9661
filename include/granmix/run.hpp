// The study of one mixture (`granmix run`) and of a grid of mixtures (`granmix sweep`):
// the protocol stages in order, analysis of every relaxed state, bulk modulus by perturbation,
// checkpoints so that an interrupted run resumes without losing finished work.
#pragma once
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "granmix/config.hpp"
#include "granmix/snapshot.hpp"

namespace granmix {

struct RunOptions {
  bool progress = true;  ///< progress line on stderr when it is a terminal
  std::string label;     ///< shown in the progress line
  /// Equilibrium certificate of a relaxed state (the app plugs in the SUNDIALS/KINSOL one;
  /// granmix_core stays free of SUNDIALS). Returns scalars for the row (keys eq_*), and must
  /// contain "eq_passes" (1 or 0). Empty: no certificate.
  std::function<std::map<std::string, double>(const Snapshot&)> certify;
};

/// Runs (or resumes) the protocol for cfg.mixture into `outdir`. Writes outdir/states.csv,
/// outdir/pv.csv, outdir/run.json and one snapshot per relaxed state. Returns the rows.
std::vector<nlohmann::json> run_protocol(const RunConfig& cfg, const std::string& outdir, const RunOptions& opt = {});

/// Runs every (n_b, seed) of cfg.sweep as a child process `exe run ...` (cfg.sweep.jobs at a
/// time) under outdir/runs/, skipping finished ones, then writes the combined outdir/states.csv.
void run_sweep(const RunConfig& cfg, const std::string& outdir, const std::string& exe, const RunOptions& opt = {});

/// Writes rows as CSV (union of keys; `first` columns in front) atomically.
void write_rows_csv(const std::string& path, const std::vector<nlohmann::json>& rows,
                    const std::vector<std::string>& first);
/// Reads a CSV written by write_rows_csv back into rows (numbers where they parse).
std::vector<nlohmann::json> read_rows_csv(const std::string& path);

/// Adds the paper's predictions (Eqs. csAcsB1, g_3defnbi2, isofabriceq1, pstarmain, g_sdefnbi2,
/// Bpredict; appendix C's D fit and measured p_0) to the rows of one mixture.
void add_predictions(std::vector<nlohmann::json>& rows);

/// Columns every states.csv starts with (contracts.md), in this order.
const std::vector<std::string>& state_columns();

}  // namespace granmix
