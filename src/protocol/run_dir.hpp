// The files of a run directory and how the runner reads its checkpoints back (private to
// src/protocol; the public part is in granmix/run.hpp). Layout of a run directory:
//   .lock                  held (flock) by the process writing the directory
//   config.toml            the resolved configuration (a resumed run must match it); written
//                          when the run starts, removed again if it fails before any work
//   checkpoint/prepared_pv.csv + checkpoint/prepared.h5  p-V rows of the preparation, and the
//                          relaxed state at nu_0 after it
//   checkpoint/unload_nu*.h5 + checkpoint/unloaded.json  captured unloading states, nu_c
//   checkpoint/timings.json  the stage timings so far (a resumed run adds its own)
//   state_nu*.h5 + state_nu*.json  each relaxed state and its finished row
//   beta1_nu*.h5           the relaxed A-only state of each (remove_fines_state)
//   pv.csv                 written with unloaded.json
//   states.csv, run.json   written when the run completes (run.json last)
//   log.txt                timestamped lines of every session (progress.hpp), appended
#pragma once
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace granmix {

/// nu with four decimals: the name of a state in its files ("0.8000").
std::string nu_tag(double nu);

/// The paths of the files above for the run directory `outdir`.
struct RunPaths {
  std::filesystem::path dir;         ///< the run directory
  std::filesystem::path checkpoint;  ///< dir/checkpoint

  explicit RunPaths(const std::string& outdir) : dir(outdir), checkpoint(dir / "checkpoint") {}
  static std::string tag(double nu) { return "nu" + nu_tag(nu); }  ///< "nu0.8000"
  std::string config() const { return (dir / "config.toml").string(); }
  std::string state_row(double nu) const { return (dir / ("state_" + tag(nu) + ".json")).string(); }
  std::string state_snapshot(double nu) const { return (dir / ("state_" + tag(nu) + ".h5")).string(); }
  std::string beta1_snapshot(double nu) const { return (dir / ("beta1_" + tag(nu) + ".h5")).string(); }
  std::string unload_snapshot(double nu) const { return (checkpoint / ("unload_" + tag(nu) + ".h5")).string(); }
  std::string unloaded() const { return (checkpoint / "unloaded.json").string(); }
  std::string prepared() const { return (checkpoint / "prepared.h5").string(); }
  std::string prepared_pv() const { return (checkpoint / "prepared_pv.csv").string(); }
  std::string timings() const { return (checkpoint / "timings.json").string(); }
  std::string pv() const { return (dir / "pv.csv").string(); }
  std::string states() const { return (dir / "states.csv").string(); }
  std::string run_json() const { return (dir / "run.json").string(); }
  std::string log() const { return (dir / "log.txt").string(); }
};

/// The whole file as text (empty when it cannot be read).
std::string read_text(const std::string& path);

/// j[k] exists and is a number; or_null: or null (NaN is written as null).
bool is_number(const nlohmann::json& j, const char* k);
bool is_number_or_null(const nlohmann::json& j, const char* k);

/// A checkpoint JSON file, when it parses and `problem` finds nothing wrong with it (returns
/// empty). An invalid one is not finished work: it is recomputed (its inputs are on disk, and
/// the computation is deterministic, so the result is that of an uninterrupted run), and the
/// file is moved aside (never deleted) with a warning naming it.
std::optional<nlohmann::json> read_checkpoint_json(const std::string& path,
                                                   const std::function<std::string(const nlohmann::json&)>& problem);

/// Why `u` (read from checkpoint/unloaded.json) is not a valid record of the unloading; empty
/// when it is.
std::string unloaded_problem(const nlohmann::json& u);

/// run.json parses and holds the stage timings (the last file a run writes).
bool run_json_ok(const std::string& path);

}  // namespace granmix
