// Conservation laws of the time stepper on a dense packing (the LAMMPS peer's W1 state: 1050
// spheres at nu = 0.82, about 10 contacts per particle; tests/data/packed_w1.data.gz).
//
// Energy (gamma = gamma_b = 0). Velocity Verlet is symplectic: it conserves a shadow energy
// H~ = H + O(dt^2) exactly (up to round-off), so the true energy H = E_kin + U shows a bounded
// O(dt^2) oscillation and no secular drift. For a harmonic mode of angular frequency w the
// invariant is H~ = p^2/2m + (m w^2 q^2 / 2)(1 - (w dt)^2 / 4), so
//     H - H~ = (w dt)^2 / 4 * U_mode(t),   0 <= U_mode <= E_mode,
// i.e. H oscillates with a peak-to-peak amplitude of at most (w dt)^2 / 4 times the mode's
// energy. Near a static packing the dynamics is the linearised one, q'' = -M^-1 K q, and the
// vibrational energy E_vib (energy above the static state) is shared by the modes, so
//     max_t |H(t) - H(0)| <= (w_max dt)^2 / 4 * E_vib.
// w_max^2 = lambda_max(M^-1/2 K M^-1/2) is bounded (Gershgorin) by
//     max_i sum_{contacts c of i} k (1/m_i + 1/sqrt(m_i m_j))
// (the geometric stiffness f/d of a compressed contact is ~10x smaller than k and of the
// opposite sign; we keep the bound conservative by using k alone for each block norm and
// multiplying it by 1.2). With dt = t_c/50 one contact alone gives (w dt)^2/4 = (pi/50)^2/4
// ~ 1e-3; a particle with z contacts up to z/2 times that.
//
// Momentum. Every pair force is applied as +F and -F (the dashpot too), so total momentum is
// conserved to round-off whenever gamma_b = 0, with or without gamma.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <memory>
#include <numbers>
#include <filesystem>
#include <random>

#include "granmix/lammps_data.hpp"
#include "granmix/integrator.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/system.hpp"
#include "support/data.hpp"
#include "support/packing.hpp"

using namespace granmix;
using namespace granmix::testing;

namespace {

#ifdef NDEBUG
constexpr int kEnergySteps = 100000;
constexpr int kShort = 1;
#else
constexpr int kEnergySteps = 5000;  // debug / sanitizer builds: same checks, shorter runs
constexpr int kShort = 5;
#endif

/// The W1 state (LAMMPS write_data output, shipped gzipped in tests/data/), read once per process.
const Snapshot& w1() {
  static const Snapshot s = [] {
    const auto dir = std::filesystem::temp_directory_path() / ("granmix_test_w1_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::string data = (dir / "packed_w1.data").string();
    gunzip_data("packed_w1.data", data);
    Snapshot r = read_lammps_data(data);
    std::filesystem::remove_all(dir);
    return r;
  }();
  return s;
}

Vec3 momentum(const System& sys) {
  Vec3 p{0, 0, 0};
  for (std::size_t i = 0; i < sys.particles.size(); ++i) p += sys.particles.velocity[i] / sys.particles.inv_mass[i];
  return p;
}
double momentum_scale(const System& sys) {
  double p = 0;
  for (std::size_t i = 0; i < sys.particles.size(); ++i) p += norm(sys.particles.velocity[i]) / sys.particles.inv_mass[i];
  return p;
}

/// Adds random peculiar velocities (zero total momentum unless `drift` is given) carrying the
/// kinetic energy `ke` (J).
void add_velocities(Snapshot& s, double ke, std::uint64_t seed, Vec3 drift = {0, 0, 0}) {
  random_velocities(s, 1.0, seed);
  double e = 0;
  for (std::size_t i = 0; i < s.size(); ++i) e += 0.5 * kDensity * sphere_volume(s.radius[i]) * norm2(s.velocity[i]);
  for (auto& v : s.velocity) v = v * std::sqrt(ke / e) + drift;
}

/// Gershgorin bound on w_max^2 of the linearised packing (see the file comment).
double omega_max2_bound(System& sys) {
  auto det = make_detector("hgrid");
  const auto& P = sys.particles;
  const auto c = find_contacts(*det, sys.box, P.position, P.radius);
  std::vector<double> row(P.size(), 0.0);
  const double k = sys.material.stiffness;
  for (const auto& ct : c) {
    const double mi = 1 / P.inv_mass[ct.i], mj = 1 / P.inv_mass[ct.j];
    row[ct.i] += k * (1 / mi + 1 / std::sqrt(mi * mj));
    row[ct.j] += k * (1 / mj + 1 / std::sqrt(mi * mj));
  }
  return 1.2 * *std::max_element(row.begin(), row.end());
}

TEST(Conservation, EnergyOfADensePackingWithoutDissipation) {
  Snapshot s = w1();
  ASSERT_EQ(s.size(), 1050u);
  s.material = paper_material(0.0, 0.0);
  System sys0(s);
  sys0.compute_forces();
  const double U0 = sys0.stats().potential;
  // vibrational energy: 1e-4 of the elastic energy stored at nu = 0.82 (amplitudes ~1e-3 r
  // against overlaps ~0.1 r: the contact network does not change, the dynamics is linear)
  const double ke0 = 1e-4 * U0;
  add_velocities(s, ke0, 42);
  System sys(s);
  const double dt = sys.default_time_step();
  VelocityVerlet vv;
  sys.compute_forces();
  const double E0 = sys.kinetic_energy() + sys.stats().potential;
  const double w2 = omega_max2_bound(sys);
  const double wc = std::numbers::pi / sys.min_contact_duration();  // one contact: w dt = pi / 50
  // energy above the static state: the injected kinetic energy plus what the residual forces
  // of the (not perfectly static) LAMMPS state release; bounded by twice the injected one
  // here, checked below via the mean kinetic energy (equipartition: <E_kin> = E_vib / 2).
  const std::size_t contacts0 = sys.stats().contacts;
  double max_dev = 0, sum_ke = 0, first = 0, last = 0;
  const int win = kEnergySteps / 10;
  for (int n = 1; n <= kEnergySteps; ++n) {
    vv.step(sys, dt);
    const double ke = sys.kinetic_energy();
    const double E = ke + sys.stats().potential;
    max_dev = std::max(max_dev, std::abs(E - E0));
    sum_ke += ke;
    if (n <= win) first += E / win;
    if (n > kEnergySteps - win) last += E / win;
  }
  const double mean_ke = sum_ke / kEnergySteps;
  const double e_vib = std::max(ke0, 2 * mean_ke);
  const double bound = w2 * dt * dt / 4 * e_vib;
  const double one_contact = (wc * dt) * (wc * dt) / 4 * e_vib;
  std::printf("  %d steps: E0 %.6e J, E_vib %.3e J, max|E-E0| %.3e J = %.3e E_vib; bound (w_max dt)^2/4 = %.3e "
              "E_vib (single contact %.3e); drift of 10%%-window means %.3e E_vib; contacts %zu -> %zu\n",
              kEnergySteps, E0, e_vib, max_dev, max_dev / e_vib, bound / e_vib, one_contact / e_vib,
              (last - first) / e_vib, contacts0, sys.stats().contacts);
  EXPECT_LT(2 * mean_ke, 2.0 * ke0) << "the state was not near static: E_vib is not what the bound assumes";
  EXPECT_LE(max_dev, bound) << "energy error above the O(dt^2) oscillation bound";
  // no secular drift: the means over the first and the last tenth of the run agree to a small
  // fraction of the oscillation amplitude
  EXPECT_LE(std::abs(last - first), 0.2 * bound) << "secular energy drift";
  EXPECT_NEAR(double(sys.stats().contacts), double(contacts0), 0.01 * contacts0)
      << "the contact network changed a lot: the linear bound does not apply";
}

TEST(Conservation, EnergyErrorScalesAsDtSquared) {
  // the same start, two time steps: the oscillation amplitude scales as dt^2
  Snapshot s = w1();
  ASSERT_EQ(s.size(), 1050u);
  s.material = paper_material(0.0, 0.0);
  System probe(s);
  probe.compute_forces();
  add_velocities(s, 1e-4 * probe.stats().potential, 43);
  double dev[2];
  const double fr[2] = {1.0 / 25, 1.0 / 50};
  for (int k = 0; k < 2; ++k) {
    System sys(s);
    VelocityVerlet vv;
    const double dt = sys.default_time_step(fr[k]);
    sys.compute_forces();
    const double E0 = sys.kinetic_energy() + sys.stats().potential;
    dev[k] = 0;
    const int steps = int(4000 / kShort * fr[0] / fr[k]);  // the same simulated time
    for (int n = 0; n < steps; ++n) {
      vv.step(sys, dt);
      dev[k] = std::max(dev[k], std::abs(sys.kinetic_energy() + sys.stats().potential - E0));
    }
  }
  std::printf("  max|E - E0| at t_c/25: %.3e J, at t_c/50: %.3e J, ratio %.2f (dt^2: 4)\n", dev[0], dev[1],
              dev[0] / dev[1]);
  EXPECT_NEAR(dev[0] / dev[1], 4.0, 1.0);
}

void expect_momentum_conserved(double gamma, int steps, Vec3 drift) {
  Snapshot s = w1();
  ASSERT_EQ(s.size(), 1050u);
  s.material = paper_material(gamma, 0.0);
  System probe(s);
  probe.compute_forces();
  add_velocities(s, 1e-3 * probe.stats().potential, 44, drift);
  System sys(s);
  VelocityVerlet vv;
  const double dt = sys.default_time_step();
  const Vec3 p0 = momentum(sys);
  const double scale = momentum_scale(sys);
  double worst = 0;
  for (int n = 0; n < steps; ++n) {
    vv.step(sys, dt);
    worst = std::max(worst, norm(momentum(sys) - p0));
  }
  std::printf("  gamma %.1f: |P0| %.3e, sum m|v| %.3e, max |P - P0| %.3e (relative %.1e) over %d steps\n", gamma,
              norm(p0), scale, worst, worst / scale, steps);
  // a pair force applied to one side only would change P by ~|F| dt ~ 1e-3 kg m/s per step
  EXPECT_LE(worst, 1e-12 * scale);
}

TEST(Conservation, MomentumWithoutAnyDissipation) { expect_momentum_conserved(0.0, 10000 / kShort, {0, 0, 0}); }
TEST(Conservation, MomentumWithDashpotAndNoBackgroundDamping) {
  // the dashpot is pairwise: momentum is conserved for gamma > 0 as long as gamma_b = 0; a net
  // drift velocity makes P0 != 0 and particles cross the periodic faces
  expect_momentum_conserved(1.0, 10000 / kShort, {3.0, -2.0, 1.0});
}

TEST(Conservation, BackgroundDampingDecaysMomentumExponentially) {
  // monodisperse W1: dP/dt = -(gamma_b / m) P  ->  P(t) = P0 exp(-gamma_b t / m)
  Snapshot s = w1();
  ASSERT_EQ(s.size(), 1050u);
  s.material = paper_material(1.0, 0.1);
  add_velocities(s, 1.0, 45, {5.0, 0, 0});
  System sys(s);
  VelocityVerlet vv;
  const double dt = sys.default_time_step();
  const Vec3 p0 = momentum(sys);
  const int steps = 10000 / kShort;
  for (int n = 0; n < steps; ++n) vv.step(sys, dt);
  const double m = kDensity * sphere_volume(kRadiusA);
  const double expect = p0.x * std::exp(-0.1 * steps * dt / m);
  // discrete decay per step vs exp(-c), c = gamma_b dt / m = 3.7e-5: a first-order scheme
  // (damping evaluated with the half-step velocity) is off by n c^2 / 2 ~ 7e-6 after n = 1e4
  // steps; the engine's velocity predictor (second order) by far less
  const double ratio = momentum(sys).x / expect;
  std::printf("  P(t) / (P0 exp(-gamma_b t / m)) - 1 = %.2e after %d steps\n", ratio - 1, steps);
  EXPECT_NEAR(ratio, 1.0, 1e-8) << "background damping is not second order in dt";
  EXPECT_LT(momentum(sys).x, p0.x - 0.9 * (p0.x - expect)) << "the test should see the decay";
}

}  // namespace
