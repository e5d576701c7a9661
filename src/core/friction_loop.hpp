// The force loop of a frictional system (Material::frictional()): the linear normal law plus
// the tangential spring with history (laws/tangential.hpp), torques included. A loop of its
// own, so that the frictionless loops (system.cpp, force_blocks.cpp) stay as they were; it runs
// on one thread, pair by pair over the near list.
#pragma once
#include "granmix/box.hpp"
#include "granmix/laws/linear.hpp"
#include "granmix/laws/tangential.hpp"
#include "granmix/neighbor_list.hpp"
#include "granmix/particles.hpp"
#include "granmix/system.hpp"

namespace granmix::detail {

struct FrictionInputs {
  const Vec3* v;       ///< velocities of the dashpots (the stepper's prediction of v(t+dt))
  const Vec3* w;       ///< angular velocities of the tangential dashpot
  const Vec3* v_step;  ///< velocities of the motion over the step (v(t+dt/2)), advance the springs
  const Vec3* w_step;
  double dt;           ///< s; 0 evaluates the springs as they are (no advance)
};

/// Adds forces to f and torques to tq (kForces), advancing the springs xi (aligned with
/// nl.near(); a pair that does not touch has its spring cleared); measures ForceStats
/// (kStats; the potential includes the springs' energy, `sliding` counts truncated contacts).
template <bool kForces, bool kStats>
ForceStats friction_loop(const NeighborList& nl, const Particles& p, const FrictionInputs& in, const Box& box,
                         const LinearSpringDashpot& law, const CoulombTangential& tl, Vec3* xi, Vec3* f, Vec3* tq);

}  // namespace granmix::detail
