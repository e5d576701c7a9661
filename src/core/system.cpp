#include "granmix/system.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "granmix/contact_law.hpp"
#include "core/force_blocks.hpp"
#include "core/friction_loop.hpp"
#include "core/pair_loop.hpp"
#include "granmix/parallel_for.hpp"
#include "granmix/threads.hpp"

namespace granmix {

System::System(const Snapshot& s, SystemOptions opt) : opt_(std::move(opt)) {
  s.validate();
  box = s.box;
  material = s.material;
  material.validate();
  law_ = make_contact_law(material);  // the law is chosen here, once, from material.law
  law_material_ = material;
  time = s.time;
  step = s.step;
  stage = s.stage;
  const std::size_t n = s.size();
  particles.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    particles.position[i] = box.wrap(s.position[i]);
    particles.velocity[i] = s.velocity.empty() ? Vec3{} : s.velocity[i];
    particles.radius[i] = s.radius[i];
    particles.species[i] = s.species[i];
    particles.id[i] = std::int64_t(i);
  }
  reset_masses();
  if (material.frictional()) {
    particles.enable_rotation();
    if (!s.angular_velocity.empty())
      for (std::size_t i = 0; i < n; ++i) particles.omega[i] = s.angular_velocity[i];
    history_.set_records(s.contacts);
  } else if (!s.angular_velocity.empty() || !s.contacts.empty()) {
    throw std::invalid_argument("snapshot: angular velocities or contact springs in a frictionless material (friction = 0)");
  }
  const double rmin = n ? *std::min_element(particles.radius.begin(), particles.radius.end()) : 0.0;
  if (opt_.skin_factor < 0) throw std::invalid_argument("skin_factor must be >= 0");
  if (!(opt_.near_fraction >= 0)) throw std::invalid_argument("near_fraction must be >= 0");
  nlist_ = std::make_unique<NeighborList>(make_detector(opt_.detector), opt_.skin_factor * rmin, opt_.near_fraction);
  blocks_ = std::make_unique<detail::ForceBlocks>();
}

System::~System() = default;
System::System(System&&) noexcept = default;
System& System::operator=(System&&) noexcept = default;

void System::reset_masses() {
  for (std::size_t i = 0; i < particles.size(); ++i) particles.inv_mass[i] = 1.0 / material.mass(particles.radius[i]);
}

void System::scale_mass(std::int32_t sp, double factor) {
  if (!(factor > 0)) throw std::invalid_argument("mass scaling factor must be > 0");
  for (std::size_t i = 0; i < particles.size(); ++i)
    if (particles.species[i] == sp) particles.inv_mass[i] /= factor;
}

namespace {

using detail::PairForce;
using detail::add_scaled;
using detail::kPrefetchAhead;
using detail::pair_data;
using detail::pair_force;
using detail::sub_scaled;

// The generic pair loop over the grouped neighbour list. kForces accumulates the contact
// forces into f; kStats measures ForceStats. Two traversals of the same arrays:
// - kRows: row by row (CSR), the force on the owner i kept in registers, one store per pair.
//   Best when rows are long (dense monodisperse packings: ~6 pairs per row).
// - flat: pair by pair, both forces stored. Best when most rows hold one or two pairs (a sea
//   of rattling fines), where the row loop would mispredict its exit branch once per row.
// Large systems prefetch (pair_loop.hpp, kPrefetchAhead).

template <bool kForces, bool kStats, bool kRows, bool kPrefetch, class Law>
ForceStats pair_loop(const NeighborList& nl, const Particles& p, const Vec3* v, const Box& box, const Law law,
                     Vec3* f) {
  ForceStats st;
  double maxov = 0.0;
  Vec3 shift[27];
  for (int c = 0; c < 27; ++c) shift[c] = NeighborList::image_shift(c, box.lengths());
  const Vec3 rate = box.strain_rate();
  const Vec3* x = p.position.data();
  const double* r = p.radius.data();
  const double* im = p.inv_mass.data();
  const std::int32_t* sp = p.species.data();
  const NeighborList::View list = nl.near();  // every touching pair is in it
  const Pair* pairs = list.pairs.data();
  const std::uint8_t* img = list.images.data();
  auto account = [&](std::uint32_t i, std::uint32_t j, const PairForce& pf) {
    ++st.contacts;
    st.potential += law.potential(pf.delta, effective_radius(r[i], r[j]));
    st.virial[contact_type(sp[i], sp[j])] += pf.fn * pf.dist;
    maxov = std::max(maxov, pf.delta / std::min(r[i], r[j]));
  };
  PairForce pf;
  const std::size_t np = list.pairs.size();
  auto prefetch_j = [&](std::uint32_t j) {  // what the pair loop reads of j (and writes, f_j)
    __builtin_prefetch(&x[j]);
    __builtin_prefetch(&v[j]);
    __builtin_prefetch(&r[j]);
    if constexpr (kForces) __builtin_prefetch(&f[j], 1);
  };
  if constexpr (kRows) {
    const std::uint32_t* off = list.offsets.data();
    for (const std::uint32_t i : list.rows) {
      const std::uint32_t k0 = off[i], k1 = off[i + 1];
      const Vec3 xi = x[i], vi = v[i];
      const double ri = r[i];
      Vec3 fi{0, 0, 0};
      for (std::uint32_t k = k0; k < k1; ++k) {
        if (kPrefetch && k + kPrefetchAhead < np) prefetch_j(pairs[k + kPrefetchAhead].j);
        const std::uint32_t j = pairs[k].j;
        const Vec3 d = xi - x[j] + shift[img[k]];
        // relative velocity including the affine field of the deforming box
        if (!pair_force(d, vi - v[j] + cmul(rate, d), ri + r[j], law, pair_data(law, ri, r[j], im, i, j), pf)) continue;
        if constexpr (kForces) {
          const Vec3 F = pf.s * d;  // contracted by GCC into fi + s d and f_j - s d, fused
          fi += F;
          f[j] -= F;
        }
        if constexpr (kStats) account(i, j, pf);
      }
      if constexpr (kForces) f[i] += fi;
    }
  } else {
    for (std::size_t k = 0; k < np; ++k) {
      if (kPrefetch && k + kPrefetchAhead < np) {
        __builtin_prefetch(&x[pairs[k + kPrefetchAhead].i]);
        prefetch_j(pairs[k + kPrefetchAhead].j);
      }
      const std::uint32_t i = pairs[k].i, j = pairs[k].j;
      const Vec3 d = x[i] - x[j] + shift[img[k]];
      if (!pair_force(d, v[i] - v[j] + cmul(rate, d), r[i] + r[j], law, pair_data(law, r[i], r[j], im, i, j), pf)) continue;
      if constexpr (kForces) {
        const Vec3 F = pf.s * d;
        f[i] += F;
        f[j] -= F;
      }
      if constexpr (kStats) account(i, j, pf);
    }
  }
  st.max_overlap_ratio = maxov;
  return st;
}


template <bool kForces, bool kStats>
ForceStats pair_loop(const NeighborList& nl, const Particles& p, const Vec3* v, const Box& box,
                     const ContactLaw& law, Vec3* f, bool prefetch) {
  const NeighborList::View list = nl.near();
  const bool rows = detail::row_traversal(list);
  return std::visit(
      [&](const auto& l) {
        if (prefetch)
          return rows ? pair_loop<kForces, kStats, true, true>(nl, p, v, box, l, f)
                      : pair_loop<kForces, kStats, false, true>(nl, p, v, box, l, f);
        return rows ? pair_loop<kForces, kStats, true, false>(nl, p, v, box, l, f)
                    : pair_loop<kForces, kStats, false, false>(nl, p, v, box, l, f);
      },
      law);
}

}  // namespace

int System::step_threads() const {
  return particles.size() >= opt_.threads_min_particles ? thread_count() : 1;
}

void System::compute_forces() {
  const double gb = material.background_viscosity;
  const std::size_t n = particles.size();
  const Vec3* v = particles.velocity.data();
  Vec3* f = particles.force.data();
  parallel_for(n, step_threads(), [&](std::size_t i0, std::size_t i1) {
    for (std::size_t i = i0; i < i1; ++i) f[i] = -gb * v[i];
  });
  if (frictional()) std::fill(particles.torque.begin(), particles.torque.end(), Vec3{});  // no damping of rotation
  add_contact_forces(v);
}

// Not inlined: add_contact_forces() calls it on its frictional branch, and inlined there it made
// GCC stop inlining the frictionless pair loop into add_contact_forces() (6% slower on W1).
[[gnu::noinline]] void System::add_frictional_contact_forces(const Vec3* v, const Vec3* w, const Vec3* v_step,
                                                             const Vec3* w_step, double dt) {
  if (!frictional()) throw std::logic_error("System: add_frictional_contact_forces on a frictionless system");
  nlist_->set_threads(step_threads());
  if (nlist_->update(box, particles) && opt_.sort_every_rebuilds > 0 &&
      (nlist_->rebuilds() == 1 || nlist_->rebuilds() >= last_sort_rebuild_ + std::size_t(opt_.sort_every_rebuilds)))
    sort_due_ = true;
  history_.align(*nlist_, particles);
  const ContactLaw& law = contact_law();
  const auto& lin = std::get<LinearSpringDashpot>(law);
  const CoulombTangential tl(material);
  const detail::FrictionInputs in{v, w, v_step, w_step, dt};
  Vec3* f = particles.force.data();
  Vec3* tq = particles.torque.data();
  last_blocks_ = 1;
  if (stats_requested_) {
    stats_ = detail::friction_loop<true, true>(*nlist_, particles, in, box, lin, tl, history_.springs(), f, tq);
    stats_valid_ = true;
  } else {
    detail::friction_loop<true, false>(*nlist_, particles, in, box, lin, tl, history_.springs(), f, tq);
    stats_valid_ = false;
  }
  stats_requested_ = false;
}

void System::add_contact_forces(const Vec3* v) {
  if (frictional()) [[unlikely]] {
    const Vec3* w = particles.omega.data();
    add_frictional_contact_forces(v, w, v, w, 0.0);
    return;
  }
  nlist_->set_threads(step_threads());
  if (nlist_->update(box, particles) && opt_.sort_every_rebuilds > 0 &&
      (nlist_->rebuilds() == 1 || nlist_->rebuilds() >= last_sort_rebuild_ + std::size_t(opt_.sort_every_rebuilds)))
    sort_due_ = true;
  const ContactLaw& law = contact_law();
  Vec3* f = particles.force.data();
  const int threads = step_threads();
  last_blocks_ = 1;
  if (stats_requested_) {
    // the statistics are sums over the pairs: in the serial loop, so that they too are the
    // same for every thread count (a sampling step in ~50)
    stats_ = pair_loop<true, true>(*nlist_, particles, v, box, law, f, prefetch());
    stats_valid_ = true;
  } else if (threads > 1) {
    blocks_->plan(*nlist_, particles.size(), threads);
    blocks_->add_forces(*nlist_, particles, v, box, law, f, prefetch());
    last_blocks_ = blocks_->blocks();
    stats_valid_ = false;
  } else {
    pair_loop<true, false>(*nlist_, particles, v, box, law, f, prefetch());
    stats_valid_ = false;
  }
  stats_requested_ = false;
}

const ForceStats& System::stats() const {
  if (!stats_valid_ && frictional()) {
    const Vec3* v = particles.velocity.data();
    const Vec3* w = particles.omega.data();
    const detail::FrictionInputs in{v, w, v, w, 0.0};
    // springs as they are (read only); none yet if no force evaluation aligned them
    std::vector<Vec3> none;
    Vec3* xi = const_cast<Vec3*>(history_.springs());
    if (history_.size() != nlist_->near().pairs.size()) {
      none.assign(nlist_->near().pairs.size(), Vec3{});
      xi = none.data();
    }
    stats_ = detail::friction_loop<false, true>(*nlist_, particles, in, box, std::get<LinearSpringDashpot>(contact_law()),
                                                CoulombTangential(material), xi, nullptr, nullptr);
    stats_valid_ = true;
  }
  if (!stats_valid_) {
    // measured from the current state by a separate pass (same list, same positions; the
    // dashpot part of the virial uses the current velocities)
    stats_ = pair_loop<false, true>(*nlist_, particles, particles.velocity.data(), box, contact_law(), nullptr,
                                    prefetch());
    stats_valid_ = true;
  }
  return stats_;
}

double System::kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < particles.size(); ++i)
    e += 0.5 * norm2(particles.velocity[i]) / particles.inv_mass[i];
  return e;
}

double System::rotational_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < particles.omega.size(); ++i)
    e += 0.5 * norm2(particles.omega[i]) / particles.inv_inertia(i);
  return e;
}

double System::solid_volume() const {
  double v = 0.0;
  for (double r : particles.radius) v += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  return v;
}

double System::min_contact_duration() const {
  if (particles.size() == 0) throw std::logic_error("system has no particles");
  const ContactLaw law = contact_law();
  if (std::holds_alternative<LinearSpringDashpot>(law)) {
    // t_c falls with the reduced mass alone: the two lightest particles form the shortest pair
    double m1 = INFINITY, m2 = INFINITY;
    for (double im : particles.inv_mass) {
      const double m = 1.0 / im;
      if (m < m1) { m2 = m1; m1 = m; }
      else if (m < m2) m2 = m;
    }
    if (!std::isfinite(m2)) m2 = m1;
    const double mij = Material::reduced_mass(m1, m2);
    const double tn = std::get<LinearSpringDashpot>(law).contact_duration(mij);
    // the tangential mode of a frictional contact: pi sqrt(2 m_ij / (7 k_t)), the same
    // lightest pair (laws/tangential.hpp); equal to the undamped t_c for k_t / k = 2/7
    return material.frictional() ? std::min(tn, CoulombTangential(material).contact_duration(mij)) : tn;
  }
  // Other laws also depend on the radii: the shortest over every pair of the distinct
  // (radius, mass) classes (a bidisperse packing has two; beyond 64 classes, a lower bound from
  // the extremes: the lightest reduced mass with the stiffest geometry).
  std::vector<std::pair<double, double>> cls;  // (radius, mass)
  bool many = false;
  for (std::size_t i = 0; i < particles.size() && !many; ++i) {
    const std::pair<double, double> c{particles.radius[i], 1.0 / particles.inv_mass[i]};
    if (std::find(cls.begin(), cls.end(), c) == cls.end()) cls.push_back(c);
    many = cls.size() > 64;
  }
  return with_law(law, [&](const auto& l) {
    if (many) {
      const auto [rmin, rmax] = std::minmax_element(particles.radius.begin(), particles.radius.end());
      const double mmin = 1.0 / *std::max_element(particles.inv_mass.begin(), particles.inv_mass.end());
      return l.contact_duration(0.5 * mmin, 0.5 * *rmax, *rmin) * std::sqrt(std::sqrt(*rmin / *rmax));
    }
    double t = INFINITY;
    for (std::size_t a = 0; a < cls.size(); ++a)
      for (std::size_t b = a; b < cls.size(); ++b)
        t = std::min(t, l.contact_duration(Material::reduced_mass(cls[a].second, cls[b].second),
                                           effective_radius(cls[a].first, cls[b].first),
                                           std::min(cls[a].first, cls[b].first)));
    return t;
  });
}

const ContactLaw& System::contact_law() const {
  if (!(material == law_material_)) {
    if (material.law != law_material_.law)
      throw std::logic_error("System: material.law changed from \"" + law_material_.law + "\" to \"" + material.law +
                             "\" after the system was built");
    law_ = make_contact_law(material);
    law_material_ = material;
  }
  return law_;
}

double System::default_time_step(double fraction) const { return fraction * min_contact_duration(); }

void System::scale_box(const Vec3& s) {
  const Vec3 L = box.lengths();
  box.set_lengths(cmul(L, s));
  // affine about the origin; no wrap here, so the neighbour list's pair images stay valid
  for (auto& p : particles.position) p = cmul(p, s);
}

Snapshot System::snapshot() const {
  Snapshot s;
  s.box = Box(box.lengths());
  const std::size_t n = particles.size();
  s.position.resize(n);
  s.velocity.resize(n);
  s.radius.resize(n);
  s.species.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const auto i = std::size_t(particles.id[k]);
    s.position[i] = box.wrap(particles.position[k]);  // storage may sit just outside between rebuilds
    s.velocity[i] = particles.velocity[k];
    s.radius[i] = particles.radius[k];
    s.species[i] = particles.species[k];
  }
  if (frictional()) {
    s.angular_velocity.resize(n);
    for (std::size_t k = 0; k < n; ++k) s.angular_velocity[std::size_t(particles.id[k])] = particles.omega[k];
    s.contacts = history_.records();
  }
  s.material = material;
  s.time = time;
  s.step = step;
  s.stage = stage;
  return s;
}

bool System::maintain() {
  if (!sort_due_) return false;
  sort_due_ = false;
  sort_spatially();
  nlist_->invalidate();
  last_sort_rebuild_ = nlist_->rebuilds() + 1;
  return true;
}

void System::sort_spatially() {
  const std::size_t n = particles.size();
  if (n < 2) return;
  const double rmin = *std::min_element(particles.radius.begin(), particles.radius.end());
  const Vec3& L = box.lengths();
  std::uint64_t nc[3];
  for (int k = 0; k < 3; ++k)
    nc[k] = std::uint64_t(std::clamp(std::floor(L[k] / (2.0 * rmin)), 1.0, 2048.0));
  std::vector<std::uint64_t> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = particles.position[i];
    std::uint64_t c[3];
    for (int k = 0; k < 3; ++k) c[k] = std::min<std::uint64_t>(nc[k] - 1, std::uint64_t(p[k] / L[k] * nc[k]));
    key[i] = (c[2] * nc[1] + c[1]) * nc[0] + c[0];
  }
  std::vector<std::uint32_t> perm(n);
  std::iota(perm.begin(), perm.end(), 0u);
  std::stable_sort(perm.begin(), perm.end(), [&](std::uint32_t a, std::uint32_t b) { return key[a] < key[b]; });
  particles.permute(perm);
}

}  // namespace granmix
