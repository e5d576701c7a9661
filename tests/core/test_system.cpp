// System: construction from a snapshot, masses and time step, the force evaluation (contact law,
// background damping, affine relative velocity, per-type virial), spatial sorting and the
// affine deformation of the box under VelocityVerlet.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "granmix/integrator.hpp"
#include "granmix/system.hpp"
#include "support/packing.hpp"

using namespace granmix;
using namespace granmix::testing;

namespace {

Snapshot pair_snapshot(double ri, double rj, double overlap, Vec3 axis = {1, 0, 0}, int si = 0, int sj = 0) {
  Snapshot s;
  const double L = 10 * std::max(ri, rj);
  s.box = Box({L, 1.1 * L, 1.3 * L});
  axis = axis / norm(axis);
  const Vec3 c{0.01 * L, 0.5 * L, 0.99 * L};  // near faces: the pair straddles the boundary
  const double d = ri + rj - overlap;
  s.position = {c, c + d * axis};
  s.radius = {ri, rj};
  s.species = {si, sj};
  s.material = paper_material(1.0, 0.1);
  return s;
}

}  // namespace

TEST(System, ConstructionWrapsAndSetsMasses) {
  Snapshot s = pair_snapshot(1.5e-3, 2e-4, 0.0, {1, 0, 0}, 0, 1);
  s.position[0] = s.position[0] - Vec3{0.02, 0, 0};  // outside the box: wrapped by System
  System sys(s);
  for (const auto& x : sys.particles.position)
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(x[k], 0);
      EXPECT_LT(x[k], sys.box.lengths()[k]);
    }
  EXPECT_NEAR(1 / sys.particles.inv_mass[0], kDensity * sphere_volume(1.5e-3), 1e-18);
  EXPECT_NEAR(1 / sys.particles.inv_mass[1], kDensity * sphere_volume(2e-4), 1e-20);
  EXPECT_EQ(sys.particles.id[1], 1);
  EXPECT_NEAR(sys.solid_volume(), sphere_volume(1.5e-3) + sphere_volume(2e-4), 1e-20);
  EXPECT_NEAR(sys.volume_fraction(), sys.solid_volume() / sys.box.volume(), 1e-15);
  sys.scale_mass(1, 100.0);
  EXPECT_NEAR(1 / sys.particles.inv_mass[1], 100 * kDensity * sphere_volume(2e-4), 1e-18);
  EXPECT_THROW(sys.scale_mass(1, 0.0), std::invalid_argument);
  sys.reset_masses();
  EXPECT_NEAR(1 / sys.particles.inv_mass[1], kDensity * sphere_volume(2e-4), 1e-20);
  SystemOptions bad;
  bad.skin_factor = -1;
  EXPECT_THROW(System(s, bad), std::invalid_argument);
  bad = SystemOptions{};
  bad.detector = "nonsense";
  EXPECT_THROW(System(s, bad), std::invalid_argument);
  s.radius[0] = -1;
  EXPECT_THROW(System{s}, std::invalid_argument);
}

TEST(System, DefaultTimeStepFromTheLightestPairPresent) {
  const Material m = paper_material();
  auto mass = [&](double r) { return m.mass(r); };
  const double rA = 1.5e-3, rB = 0.13 * rA;
  {  // A only: t_c(AA)
    Snapshot s = pair_snapshot(rA, rA, -1e-4);
    System sys(s);
    EXPECT_NEAR(sys.default_time_step() / (m.contact_duration(rA, rA) / 50), 1, 1e-12);
  }
  {  // one A and one B: the lightest pair that exists is A-B
    Snapshot s = pair_snapshot(rA, rB, -1e-4, {1, 0, 0}, 0, 1);
    System sys(s);
    EXPECT_NEAR(sys.min_contact_duration() / m.contact_duration(Material::reduced_mass(mass(rA), mass(rB))), 1, 1e-12);
  }
  {  // two B: B-B sets it
    Snapshot s = pair_snapshot(rA, rB, -1e-4, {1, 0, 0}, 0, 1);
    s.position.push_back({0.5 * s.box.lengths().x, 0.5 * s.box.lengths().y, 0.5 * s.box.lengths().z});
    s.radius.push_back(rB);
    s.species.push_back(1);
    System sys(s);
    EXPECT_NEAR(sys.default_time_step(0.02) / (0.02 * m.contact_duration(rB, rB)), 1, 1e-12);
    EXPECT_NEAR(sys.default_time_step() / sys.default_time_step(1.0 / 50), 1, 1e-15);
  }
}

TEST(System, ContactForceBackgroundDampingAndStats) {
  const double ri = 1.5e-3, rj = 1e-3, ov = 2e-5;
  for (const Vec3 axis : {Vec3{1, 0, 0}, Vec3{-1, 2, 0.5}}) {
    Snapshot s = pair_snapshot(ri, rj, ov, axis, 0, 1);
    s.velocity = {{0.3, 0, 0}, {0, -0.2, 0.1}};
    System sys(s);
    sys.compute_forces();
    const Vec3 n = axis / norm(axis);  // from particle 0 to particle 1
    const Vec3 vrel = s.velocity[0] - s.velocity[1];
    const double delta_dot = dot(vrel, n);  // approaching along n: overlap grows
    const double fn = 5e8 * ov + 1.0 * delta_dot;
    const auto& P = sys.particles;
    const std::size_t a = P.id[0] == 0 ? 0 : 1, b = 1 - a;
    const Vec3 fa = -fn * n - 0.1 * s.velocity[0];  // repulsion pushes 0 away from 1
    const Vec3 fb = fn * n - 0.1 * s.velocity[1];
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(P.force[a][k], fa[k], 1e-9 * fn);
      EXPECT_NEAR(P.force[b][k], fb[k], 1e-9 * fn);
    }
    const ForceStats& st = sys.stats();
    EXPECT_EQ(st.contacts, 1u);
    EXPECT_NEAR(st.potential, 0.5 * 5e8 * ov * ov, 1e-12 * st.potential);
    EXPECT_NEAR(st.virial[1], fn * (ri + rj - ov), 1e-9 * fn * ri) << "A-B contact: type 1";
    EXPECT_EQ(st.virial[0], 0);
    EXPECT_EQ(st.virial[2], 0);
    EXPECT_NEAR(sys.pressure(), fn * (ri + rj - ov) / (3 * sys.box.volume()), 1e-9 * sys.pressure());
    EXPECT_NEAR(st.max_overlap_ratio, ov / rj, 1e-9);
    const double ke = 0.5 * (norm2(s.velocity[0]) / P.inv_mass[a] + norm2(s.velocity[1]) / P.inv_mass[b]);
    EXPECT_NEAR(sys.kinetic_energy(), ke, 1e-12 * ke);
  }
  EXPECT_EQ(contact_type(0, 0), 0);
  EXPECT_EQ(contact_type(0, 1), 1);
  EXPECT_EQ(contact_type(1, 0), 1);
  EXPECT_EQ(contact_type(1, 1), 2);
}

TEST(System, SeparatedPairHasNoForce) {
  Snapshot s = pair_snapshot(1e-3, 1e-3, -1e-9);
  System sys(s);
  sys.compute_forces();
  EXPECT_EQ(sys.stats().contacts, 0u);
  EXPECT_EQ(norm(sys.particles.force[0]), 0);
  EXPECT_EQ(sys.pressure(), 0);
}

TEST(System, DashpotSeesTheAffineRelativeVelocity) {
  // two particles at rest (no peculiar velocity) in a compressing box approach with the affine
  // field: delta_dot = -(eps_dot o d) . d / |d|, d = x_0 - x_1
  const double r = 1e-3, ov = 1e-5;
  Snapshot s = pair_snapshot(r, r, ov, {1, 1, 0});
  s.material = paper_material(1.0, 0.0);
  System sys(s);
  const Vec3 rate{-3.0, -1.0, 0.0};
  sys.box.set_strain_rate(rate);
  sys.compute_forces();
  const Vec3 n = Vec3{1, 1, 0} / std::sqrt(2.0);
  const Vec3 d = -(2 * r - ov) * n;  // x_0 - x_1
  const double delta_dot = -dot(cmul(rate, d), d) / norm(d);
  ASSERT_GT(delta_dot, 0) << "compression closes the gap";
  const double fn = 5e8 * ov + delta_dot;
  const std::size_t a = sys.particles.id[0] == 0 ? 0 : 1;
  EXPECT_NEAR(dot(sys.particles.force[a], n), -fn, 1e-9 * fn);
}

TEST(System, AffineDeformationMovesPositionsAndBox) {
  // a lone particle at rest follows the affine field: x_k(t) = x_k(0) exp(rate_k t), v stays 0
  Snapshot s;
  s.box = Box({1e-2, 2e-2, 3e-2});
  s.position = {{2e-3, 5e-3, 2.9e-2}};
  s.radius = {1e-3};
  s.species = {0};
  System sys(s);
  const Vec3 rate{-100.0, 50.0, -10.0};
  sys.box.set_strain_rate(rate);
  VelocityVerlet vv;
  const double dt = 1e-6;
  for (int n = 0; n < 1000; ++n) vv.step(sys, dt);
  const double t = 1000 * dt;
  EXPECT_NEAR(sys.time, t, 1e-15);
  EXPECT_EQ(sys.step, 1000);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(sys.box.lengths()[k] / (s.box.lengths()[k] * std::exp(rate[k] * t)), 1, 1e-12);
    EXPECT_NEAR(sys.particles.position[0][k] / (s.position[0][k] * std::exp(rate[k] * t)), 1, 1e-12);
  }
  EXPECT_EQ(norm(sys.particles.velocity[0]), 0);
}

TEST(System, ScaleBoxIsAffine) {
  PackingSpec spec;
  spec.n_a = 50;
  spec.nu = 0.3;
  Snapshot s = random_packing(spec);
  System sys(s);
  const Vec3 f{0.9, 1.1, 1.0};
  sys.scale_box(f);
  for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(sys.box.lengths()[k], s.box.lengths()[k] * f[k]);
  const Snapshot out = sys.snapshot();
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(out.position[i][k], s.position[i][k] * f[k], 1e-15);
}

TEST(System, SpatialSortingKeepsInputOrderAndPhysics) {
  // the same dynamics with re-sorting after every rebuild and without: same trajectory up to
  // round-off, and snapshot() always reports particles in input order
  PackingSpec spec;
  spec.n_a = 100;
  spec.n_b = 300;
  spec.size_ratio = 0.3;
  spec.nu = 0.3;
  spec.seed = 4;
  Snapshot s = random_gas(spec);
  random_velocities(s, 300.0, 6);  // m/s: fines cross half the skin in ~100 steps
  s.material = paper_material();
  SystemOptions sorted, unsorted;
  sorted.sort_every_rebuilds = 1;
  unsorted.sort_every_rebuilds = 0;
  System a(s, sorted), b(s, unsorted);
  VelocityVerlet va, vb;
  const double dt = a.default_time_step();
  a.box.set_isotropic_strain_rate(-0.01 / (300 * dt));
  b.box.set_isotropic_strain_rate(-0.01 / (300 * dt));
  for (int n = 0; n < 300; ++n) {
    va.step(a, dt);
    vb.step(b, dt);
  }
  EXPECT_GT(a.neighbor_list().rebuilds(), 2u);
  bool permuted = false;
  for (std::size_t k = 0; k < a.particles.size(); ++k) permuted |= a.particles.id[k] != std::int64_t(k);
  EXPECT_TRUE(permuted) << "sorting should have changed the storage order";
  const Snapshot sa = a.snapshot(), sb = b.snapshot();
  ASSERT_EQ(sa.size(), s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(sa.radius[i], s.radius[i]);
    EXPECT_EQ(sa.species[i], s.species[i]);
    EXPECT_LT(norm(sa.box.minimum_image(sa.position[i] - sb.position[i])), 1e-12 * s.radius[i]);
    EXPECT_LT(norm(sa.velocity[i] - sb.velocity[i]), 1e-9 * (norm(sb.velocity[i]) + 1e-3));
  }
  EXPECT_EQ(a.stats().contacts, b.stats().contacts);
  EXPECT_NEAR(a.stats().potential, b.stats().potential, 1e-9 * (b.stats().potential + 1e-30));
}

TEST(System, SnapshotRoundTripThroughSystem) {
  PackingSpec spec;
  spec.n_a = 20;
  spec.n_b = 20;
  spec.size_ratio = 0.5;
  Snapshot s = random_packing(spec);
  random_velocities(s, 1.0, 3);
  s.time = 2.5;
  s.step = 7;
  s.stage = "x";
  s.material = paper_material(0.7, 0.05);
  const System sys(s);
  const Snapshot out = sys.snapshot();
  EXPECT_EQ(out.time, 2.5);
  EXPECT_EQ(out.step, 7);
  EXPECT_EQ(out.stage, "x");
  EXPECT_EQ(out.material.viscosity, 0.7);
  EXPECT_EQ(out.material.background_viscosity, 0.05);
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(out.position[i].x, s.position[i].x);
    EXPECT_EQ(out.velocity[i].y, s.velocity[i].y);
  }
}

TEST(Stepper, Factory) {
  EXPECT_EQ(make_stepper("velocity-verlet")->name(), "velocity-verlet");
  EXPECT_EQ(make_stepper("verlet")->name(), "velocity-verlet");
  EXPECT_THROW(make_stepper("rk4"), std::invalid_argument);
}

TEST(System, SnapshotPositionsStayInsideTheBox) {
  // contracts.md: every coordinate of a written snapshot is in [0, L). Particles drifting across
  // the faces for many steps (and several neighbour rebuilds) must still come out wrapped.
  PackingSpec spec;
  spec.n_a = 60;
  spec.n_b = 60;
  spec.size_ratio = 0.5;
  spec.nu = 0.2;
  spec.seed = 12;
  Snapshot s = random_gas(spec);
  random_velocities(s, 50.0, 13);
  for (auto& v : s.velocity) v += Vec3{400, -300, 200};  // m/s: every particle crosses faces
  s.material = paper_material(1.0, 0.0);
  System sys(s);
  VelocityVerlet vv;
  const double dt = sys.default_time_step();
  for (int n = 0; n < 2000; ++n) {
    vv.step(sys, dt);
    if (n % 97 == 0 || n > 1990) {
      const Snapshot out = sys.snapshot();
      for (const auto& x : out.position)
        for (int k = 0; k < 3; ++k) {
          ASSERT_GE(x[k], 0.0) << "step " << n;
          ASSERT_LT(x[k], out.box.lengths()[k]) << "step " << n;
        }
    }
  }
  EXPECT_GT(sys.neighbor_list().rebuilds(), 3u);
}

TEST(System, SortSpatiallyWithPositionsJustOutsideTheBox) {
  // Between list rebuilds the storage positions may sit slightly outside [0, L) (the Verlet
  // list wraps only at rebuilds). A re-sort at such a moment (sort_spatially is public) must
  // neither misbehave (the cell key of a negative coordinate) nor change the physics.
  PackingSpec spec;
  spec.n_a = 80;
  spec.nu = 0.3;
  spec.seed = 21;
  Snapshot s = random_gas(spec);
  random_velocities(s, 1.0, 22);
  for (auto& v : s.velocity) v += Vec3{-300, -300, -300};  // everything drifts across x, y, z = 0
  s.material = paper_material(1.0, 0.0);
  System sys(s);
  VelocityVerlet vv;
  const double dt = sys.default_time_step();
  bool outside = false;
  for (int n = 0; n < 400 && !outside; ++n) {
    vv.step(sys, dt);
    for (const auto& x : sys.particles.position) outside |= x.x < 0 || x.y < 0 || x.z < 0;
  }
  ASSERT_TRUE(outside) << "storage stayed wrapped: the test would check nothing";
  sys.compute_forces();
  const Snapshot before = sys.snapshot();
  std::vector<Vec3> f_before(s.size());
  for (std::size_t k = 0; k < s.size(); ++k) f_before[std::size_t(sys.particles.id[k])] = sys.particles.force[k];
  sys.sort_spatially();
  sys.neighbor_list().invalidate();
  sys.compute_forces();
  const Snapshot after = sys.snapshot();
  for (std::size_t k = 0; k < s.size(); ++k) {
    const std::size_t i = std::size_t(sys.particles.id[k]);
    EXPECT_LT(norm(sys.particles.force[k] - f_before[i]), 1e-9 * (norm(f_before[i]) + 1e-12));
  }
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_EQ(after.position[i].x, before.position[i].x);
}

namespace {

// O(N^2) reference of System::compute_forces: every pair under the minimum image, the linear
// spring-dashpot law with the affine relative velocity, background damping, and the stats.
struct RefForces {
  std::vector<Vec3> f;  // input order
  ForceStats st;
};
RefForces reference_forces(const Snapshot& s, const Vec3& rate) {
  const std::size_t n = s.size();
  RefForces out;
  out.f.assign(n, Vec3{});
  const Material& m = s.material;
  for (std::size_t i = 0; i < n; ++i) out.f[i] = -m.background_viscosity * s.velocity[i];
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const Vec3 d = ref_minimum_image(s.box.lengths(), s.position[i] - s.position[j]);
      const double cut = s.radius[i] + s.radius[j], l = norm(d);
      if (l >= cut) continue;
      const Vec3 nrm = d / l;
      const double delta = cut - l;
      const double delta_dot = -dot(s.velocity[i] - s.velocity[j] + cmul(rate, d), nrm);
      const double fn = m.stiffness * delta + m.viscosity * delta_dot;
      out.f[i] += fn * nrm;
      out.f[j] -= fn * nrm;
      ++out.st.contacts;
      out.st.potential += 0.5 * m.stiffness * delta * delta;
      out.st.virial[contact_type(s.species[i], s.species[j])] += fn * l;
      out.st.max_overlap_ratio = std::max(out.st.max_overlap_ratio, delta / std::min(s.radius[i], s.radius[j]));
    }
  return out;
}

void expect_forces_match_reference(const Snapshot& s0, bool request_stats, bool prefetch) {
  Snapshot s = s0;
  random_velocities(s, 0.05, 11);
  SystemOptions opt;
  opt.prefetch_min_particles = prefetch ? 0 : std::size_t(-1);
  System sys(s, opt);
  ASSERT_EQ(sys.prefetch(), prefetch);
  const Vec3 rate{-3.0, -2.0, -1.0};
  sys.box.set_strain_rate(rate);
  if (request_stats) sys.request_stats();
  sys.compute_forces();
  const RefForces ref = reference_forces(sys.snapshot(), rate);
  double fscale = 0.0;
  for (const auto& fi : ref.f) fscale = std::max(fscale, norm(fi));
  ASSERT_GT(ref.st.contacts, 0u);
  const auto& P = sys.particles;
  for (std::size_t k = 0; k < P.size(); ++k) {
    const Vec3 e = P.force[k] - ref.f[std::size_t(P.id[k])];
    ASSERT_LT(norm(e), 1e-10 * fscale) << "particle " << P.id[k];
  }
  const ForceStats& st = sys.stats();
  EXPECT_EQ(st.contacts, ref.st.contacts);
  EXPECT_NEAR(st.potential, ref.st.potential, 1e-10 * ref.st.potential);
  for (int t = 0; t < 3; ++t) EXPECT_NEAR(st.virial[t], ref.st.virial[t], 1e-10 * std::abs(ref.st.virial_total()));
  EXPECT_NEAR(st.max_overlap_ratio, ref.st.max_overlap_ratio, 1e-12);
}

Snapshot packing_for_forces(int na, int nb, double q, double nu) {
  PackingSpec spec;
  spec.n_a = na;
  spec.n_b = nb;
  spec.size_ratio = q;
  spec.nu = nu;
  spec.seed = 5;
  Snapshot s = random_packing(spec);
  s.material = paper_material(1.0, 0.1);
  return s;
}

}  // namespace

// The force loop traverses the owner-grouped list row by row when rows are long (dense
// monodisperse) and pair by pair when most rows hold one or two pairs (fines in a coarse
// skeleton): both traversals, with the statistics measured in the loop or on demand, with and
// without prefetching (large systems), equal an O(N^2) reference to round-off.
TEST(System, ForcesAndStatsEqualTheBruteForceReferenceInBothTraversals) {
  const Snapshot dense = packing_for_forces(300, 0, 1.0, 0.80);
  const Snapshot dilute = packing_for_forces(60, 900, 0.13, 0.45);
  for (bool req : {true, false})
    for (bool prefetch : {false, true}) {
      SCOPED_TRACE(std::string(req ? "stats in the loop" : "stats on demand") + (prefetch ? ", prefetching" : ""));
      expect_forces_match_reference(dense, req, prefetch);
      expect_forces_match_reference(dilute, req, prefetch);
    }
  // the two cases really take the two traversals (the threshold is 4 pairs per row)
  for (const Snapshot* s : {&dense, &dilute}) {
    System sys(*s);
    sys.compute_forces();
    const auto near = sys.neighbor_list().near();
    const double per_row = double(near.pairs.size()) / double(near.rows.size());
    if (s == &dense) EXPECT_GE(per_row, 4.0);
    else EXPECT_LT(per_row, 4.0);
    for (const std::uint32_t i : near.rows)
      for (std::uint32_t k = near.offsets[i]; k < near.offsets[i + 1]; ++k) ASSERT_EQ(near.pairs[k].i, i);
  }
}
