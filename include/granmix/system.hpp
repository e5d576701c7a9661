// The simulated system: particles + periodic box + material + neighbour list, and the force
// evaluation ("rate function" of the ODE dx/dt = v, dv/dt = F(x, v)/m).
#pragma once
#include <array>
#include <memory>
#include <string>

#include "granmix/box.hpp"
#include "granmix/contact_history.hpp"
#include "granmix/contact_law.hpp"
#include "granmix/material.hpp"
#include "granmix/neighbor_list.hpp"
#include "granmix/particles.hpp"
#include "granmix/snapshot.hpp"

namespace granmix {

namespace detail {
class ForceBlocks;  // the threaded force loop (src/core/force_blocks.hpp)
}

/// What one force evaluation measured (over the contacts with overlap > 0).
struct ForceStats {
  std::size_t contacts = 0;
  double potential = 0.0;                         ///< J, elastic energy
  std::array<double, 3> virial{0, 0, 0};          ///< sum over contacts of l . f (J) per type AA, AB, BB
  double max_overlap_ratio = 0.0;                 ///< max delta / min(r_i, r_j)
  std::size_t sliding = 0;                        ///< frictional contacts at Coulomb's limit
  double virial_total() const { return virial[0] + virial[1] + virial[2]; }
};

struct SystemOptions {
  std::string detector = "hgrid";
  /// Verlet skin as a multiple of the smallest radius; 0 = detect every step.
  double skin_factor = 0.4;
  /// Skin of the near list (NeighborList::near) as a fraction of the Verlet skin; the force
  /// loop runs over the near list. 0 (or >= 1) disables it.
  double near_fraction = 0.25;
  /// Re-sort particle storage by grid cell every this many list rebuilds (0 = never).
  int sort_every_rebuilds = 20;
  /// The force loop prefetches the data of pairs ahead in the list for systems of at least
  /// this many particles: it pays when the particle data are beyond the caches and costs when
  /// they are not (docs/performance.md, "Out of cache"). Changes no result, only speed.
  std::size_t prefetch_min_particles = std::size_t(1) << 17;
  /// Systems of fewer particles run every step on one thread, whatever thread_count() says:
  /// below ~5e4 particles threads did not pay where they were measured (docs/performance.md,
  /// "Threads"). Changes no result, only speed.
  std::size_t threads_min_particles = 50000;
};

class System {
 public:
  System(const Snapshot& s, SystemOptions opt = {});
  ~System();
  System(System&&) noexcept;
  System& operator=(System&&) noexcept;

  Particles particles;
  Box box;
  Material material;
  double time = 0.0;
  std::int64_t step = 0;
  std::string stage;

  /// Recomputes every force (contact law + background damping). Never reorders storage (see
  /// maintain()). Runs on thread_count() threads (threads.hpp) with a result that does not
  /// depend on their number. The force statistics are measured in the same pass only if request_stats()
  /// was called since the previous evaluation; otherwise stats() measures them on demand.
  void compute_forces();
  /// The contact part of compute_forces(): adds the contact forces, with the dashpots evaluated
  /// at velocities v (indexed like particles), to particles.force, which the caller has set
  /// (background damping included). For steppers that fuse that setting into their own pass
  /// over the particles (VelocityVerlet); everything else about compute_forces() holds.
  void add_contact_forces(const Vec3* v);
  /// The contact part of a frictional step (frictional() only): like add_contact_forces(v), the
  /// dashpots at velocities v and angular velocities w, torques added to particles.torque (set
  /// by the caller), and each contact's tangential spring advanced by the motion over the step
  /// of length dt at the velocities v_step, w_step (laws/tangential.hpp). add_contact_forces(v)
  /// and compute_forces() evaluate a frictional system with the springs as they are (dt = 0).
  void add_frictional_contact_forces(const Vec3* v, const Vec3* w, const Vec3* v_step, const Vec3* w_step, double dt);
  /// True when the system was built with friction (material.friction > 0): particles rotate,
  /// contacts keep tangential springs, the force loop is the frictional one, on one thread.
  bool frictional() const { return particles.rotates(); }
  /// The tangential springs (frictional systems; empty otherwise).
  const ContactHistory& contact_history() const { return history_; }
  ContactHistory& contact_history() { return history_; }
  /// The rotational kinetic energy, J (0 for a frictionless system).
  double rotational_energy() const;
  /// Asks the next compute_forces() to measure ForceStats in its pair loop (sampling steps):
  /// the statistics cost about a quarter of the pair loop, so steps that nobody samples skip them.
  void request_stats() { stats_requested_ = true; }
  /// Re-sorts particle storage when a re-sort is due (after neighbour rebuilds); all arrays,
  /// forces included, are permuted together. Steppers call this at the start of a step, when
  /// no per-particle scratch data of theirs is live. Returns true if storage was reordered.
  bool maintain();
  /// Statistics of the last force evaluation: from its pair loop if requested, else measured
  /// now by a separate pass over the list (identical except that the dashpot part of the virial
  /// then uses the velocities of now, not those the forces were evaluated with).
  const ForceStats& stats() const;
  NeighborList& neighbor_list() { return *nlist_; }
  /// The contact law, chosen from material.law when the system was built; its parameters
  /// follow later changes of `material` (FIRE switches the dashpot off that way).
  const ContactLaw& contact_law() const;
  const SystemOptions& options() const { return opt_; }
  bool prefetch() const { return particles.size() >= opt_.prefetch_min_particles; }
  /// Threads of a step's per-particle and per-pair loops: thread_count() (threads.hpp), or 1 for
  /// systems too small for threads to pay.
  int step_threads() const;
  /// Blocks of the last force evaluation (force_blocks.hpp): 1 for the serial loop.
  int force_blocks() const { return last_blocks_; }

  double kinetic_energy() const;  ///< J, of the peculiar velocities
  double solid_volume() const;    ///< m^3, sum of sphere volumes
  double volume_fraction() const { return solid_volume() / box.volume(); }
  /// Pressure P = tr(sigma)/3 (Pa) from the last force evaluation (contact part only).
  double pressure() const { return stats_.virial_total() / (3.0 * box.volume()); }
  /// Largest stable-by-default time step: min t_c / 50 over the pairs present (the law's
  /// shortest collision: contact_law.hpp; with friction also the tangential mode's period,
  /// CoulombTangential::contact_duration).
  double default_time_step(double fraction = 1.0 / 50.0) const;
  double min_contact_duration() const;

  /// Scales the box affinely by factor s per axis (positions follow).
  void scale_box(const Vec3& s);
  /// Sets every particle's mass from density (undoes mass scaling).
  void reset_masses();
  /// Multiplies the mass of species B by `factor` (density scaling of the fines).
  void scale_mass(std::int32_t species, double factor);

  /// The state in input order, as a snapshot.
  Snapshot snapshot() const;
  /// Spatially re-sorts storage (by cell of a grid of edge ~ 2 r_min); ids keep input order.
  /// Positions must not be moved discontinuously between neighbour rebuilds (pair images are
  /// cached): code that teleports particles calls neighbor_list().invalidate().
  void sort_spatially();

 private:
  SystemOptions opt_;
  std::unique_ptr<NeighborList> nlist_;
  std::unique_ptr<detail::ForceBlocks> blocks_;
  ContactHistory history_;
  int last_blocks_ = 1;
  mutable ContactLaw law_{LinearSpringDashpot(Material{})};
  mutable Material law_material_;
  mutable ForceStats stats_;
  mutable bool stats_valid_ = false;
  bool stats_requested_ = false;
  std::size_t last_sort_rebuild_ = 0;
  bool sort_due_ = false;
};

}  // namespace granmix
