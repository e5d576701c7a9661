// Mixture generation: N_A coarse and N_B fine spheres in a cubic periodic box (paper section 2).
#pragma once
#include "granmix/config.hpp"
#include "granmix/snapshot.hpp"

namespace granmix {

/// Random non-overlapping insertion (random sequential addition) at volume fraction nu_init,
/// species interleaved, random velocities with zero total momentum and rms speed `speed`
/// (m/s). Deterministic for a given seed. Throws when insertion fails (nu_init too high).
Snapshot make_random_gas(const MixtureConfig& m, const Material& mat, double nu_init, double speed);

/// Total solid volume of the mixture (m^3); the same for every N_B (paper section 2).
double solid_volume(const MixtureConfig& m);

}  // namespace granmix
