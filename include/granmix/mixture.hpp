// Mixture generation: N_A coarse and N_B fine spheres in a cubic periodic box (paper section 2).
#pragma once
#include <cstdint>
#include <string>

#include "granmix/config.hpp"
#include "granmix/snapshot.hpp"

namespace granmix {

/// Random non-overlapping insertion (random sequential addition) at volume fraction nu_init,
/// species interleaved, random velocities with zero total momentum and rms speed `speed`
/// (m/s). Deterministic for a given seed. Throws when insertion fails (nu_init too high).
Snapshot make_random_gas(const MixtureConfig& m, const Material& mat, double nu_init, double speed);

/// Total solid volume of the mixture (m^3); the same for every N_B (paper section 2).
double solid_volume(const MixtureConfig& m);

/// Estimated peak resident memory of one `granmix run` of this mixture, in bytes:
/// kRunBaseBytes + kRunBytesPerParticle (n_a + n_b), above the peak RSS of runs measured from
/// N = 1050 to 210000 (at most 7.8 kB per particle, docs/performance.md).
/// The sparse direct solvers of a state (KLU, LDLT) fill in faster than N: for very large N
/// this is the least a run needs, so what it refuses certainly cannot fit.
std::uint64_t estimated_run_bytes(const MixtureConfig& m);
inline constexpr std::uint64_t kRunBaseBytes = 64ull << 20;
inline constexpr std::uint64_t kRunBytesPerParticle = 8192;

/// What a process may use: the machine's physical memory, or the address-space limit
/// (ulimit -v) when lower.
struct MemoryLimit {
  std::uint64_t bytes;
  std::string what;  ///< "physical memory" or "the address-space limit (ulimit -v)"
};
MemoryLimit available_memory();

/// Refuses, before anything is allocated, what cannot fit in `limit`: one run (check =
/// Check::run), or the sweep.jobs largest runs of the grid at once (Check::sweep).
/// Throws std::invalid_argument naming the estimate and the limit.
void check_memory(const RunConfig& c, Check check, const MemoryLimit& limit = available_memory());

}  // namespace granmix
