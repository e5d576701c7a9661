// KINSOL equilibrium certificate: returns a perturbed lattice to the lattice, certifies a
// relaxed packing, refuses non-static states; FIRE relaxation.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "eq_helpers.hpp"
#include "granmix/equilibrium.hpp"
#include "granmix/fire.hpp"

using namespace granmix;
using namespace granmix::eqtest;

namespace {
/// Random displacements of amplitude amp (zero mean) added to every position.
Snapshot perturbed(Snapshot s, double amp, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-amp, amp);
  std::vector<Vec3> d(s.size());
  Vec3 mean{};
  for (auto& v : d) {
    v = {U(rng), U(rng), U(rng)};
    mean += v;
  }
  mean = mean / double(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) s.position[i] = s.box.wrap(s.position[i] + d[i] - mean);
  return s;
}

double max_distance(const Box& box, const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, norm(box.minimum_image(a[i] - b[i])));
  return m;
}
}  // namespace

TEST(Certificate, PerturbedFccLatticeReturnsToLattice) {
  const double delta = 0.02 * kR;
  const Snapshot lattice = fcc_lattice(3, kR, delta);
  const Snapshot s = perturbed(lattice, 0.2 * delta, 7);
  CertificateOptions o;
  o.keep_positions = true;
  const Certificate c = certify_equilibrium(s, o);
  ASSERT_TRUE(c.converged) << c.kinsol_flag_name << ": " << c.reason;
  EXPECT_FALSE(c.passes);  // the input was not in equilibrium
  EXPECT_GT(c.residual_before, 1e-2);
  EXPECT_LT(c.residual_after, 1e-11);
  EXPECT_GT(c.correction, 0.01);
  EXPECT_LE(c.iterations, 10);
  EXPECT_EQ(c.non_rattlers, lattice.size());
  EXPECT_EQ(c.contacts, 6 * lattice.size());
  EXPECT_EQ(c.contacts_opened + c.contacts_closed, 0u);
  ASSERT_EQ(c.positions.size(), s.size());
  EXPECT_LT(max_distance(s.box, c.positions, lattice.position), 1e-9 * delta);
  std::printf("perturbed fcc (N=%zu, 0.2 delta): %ld Newton iterations, residual %.2e -> %.2e, %.2e s\n", s.size(),
              c.iterations, c.residual_before, c.residual_after, c.seconds);
}

TEST(Certificate, PerturbedScLatticeReturnsToLattice) {
  // sc under pressure is unstable against shear (negative geometric stiffness): Newton still
  // finds the force-balanced lattice, which is why the certificate is not a stability test.
  const double delta = 0.01 * kR;
  const Snapshot lattice = sc_lattice(4, kR, delta);
  const Snapshot s = perturbed(lattice, 0.05 * delta, 9);
  CertificateOptions o;
  o.keep_positions = true;
  const Certificate c = certify_equilibrium(s, o);
  ASSERT_TRUE(c.converged) << c.reason;
  EXPECT_LT(max_distance(s.box, c.positions, lattice.position), 1e-9 * delta);
}

TEST(Certificate, LatticeAtRestPasses) {
  const Certificate c = certify_equilibrium(fcc_lattice(3, kR, 0.02 * kR));
  EXPECT_TRUE(c.passes) << c.reason;
  EXPECT_TRUE(c.kinsol_flag_name == "KIN_INITIAL_GUESS_OK" || c.kinsol_flag_name == "KIN_SUCCESS") << c.kinsol_flag_name;
  EXPECT_LE(c.iterations, 1);
  EXPECT_LT(c.residual_before, 1e-12);
  EXPECT_LT(c.correction, 1e-12);
}

TEST(Certificate, FireRelaxedPackingPasses) {
  // bidisperse random packing at nu = 0.70, FIRE to 1e-8, no polish
  const Snapshot s = jammed_packing(100, 100, 0.7, 0.70, 11, 1e-8, false);
  CertificateOptions o;
  o.keep_positions = true;
  const Certificate c = certify_equilibrium(s, o);
  EXPECT_TRUE(c.passes) << c.reason;
  EXPECT_TRUE(c.converged);
  EXPECT_LT(c.residual_before, 1e-8);
  EXPECT_LT(c.residual_after, 1e-11);
  EXPECT_LT(c.correction, 1e-3);
  EXPECT_LE(c.iterations, 5);
  EXPECT_GT(c.non_rattlers, 150u);
  EXPECT_EQ(c.contacts_opened + c.contacts_closed, 0u);
  EXPECT_EQ(c.positions.size(), s.size());
  const auto a = c.attributes();
  EXPECT_EQ(a.at("eq_passes"), 1.0);
  EXPECT_EQ(a.at("eq_residual_before"), c.residual_before);
  std::printf("FIRE-relaxed N=%zu (%zu non-rattlers, %zu contacts): %ld iterations, residual %.2e -> %.2e, "
              "correction %.2e <delta>, rattler force %.2e, %.3f s\n",
              c.particles, c.non_rattlers, c.contacts, c.iterations, c.residual_before, c.residual_after, c.correction,
              c.rattler_force, c.seconds);
  // a System gives the same certificate
  System sys(s);
  const Certificate cs = certify_equilibrium(sys, o);
  EXPECT_TRUE(cs.passes) << cs.reason;
  EXPECT_DOUBLE_EQ(cs.residual_before, c.residual_before);
}

TEST(Certificate, NonStaticStatesFail) {
  // 1. random overlapping positions: far from equilibrium
  {
    const Snapshot s = random_overlapping(100, 100, 0.7, 0.70, 4);
    const Certificate c = certify_equilibrium(s);
    EXPECT_FALSE(c.passes);
    EXPECT_FALSE(c.reason.empty());
    std::printf("random state: converged=%d flag=%s residual %.2e correction %.2e; reason: %s\n", int(c.converged),
                c.kinsol_flag_name.c_str(), c.residual_before, c.correction, c.reason.c_str());
  }
  // 2. a packing only partly relaxed (FIRE to 1e-3): residual check fails
  {
    const Snapshot s = jammed_packing(100, 100, 0.7, 0.70, 11, 1e-3, false);
    const Certificate c = certify_equilibrium(s);
    EXPECT_FALSE(c.passes);
    EXPECT_GT(c.residual_before, 1e-6);
  }
  // 3. a static packing given velocities: kinetic-energy check fails
  {
    Snapshot s = jammed_packing(100, 100, 0.7, 0.70, 11);
    s.velocity.assign(s.size(), Vec3{1.0, 0, 0});
    const Certificate c = certify_equilibrium(s);
    EXPECT_FALSE(c.passes);
    EXPECT_GT(c.kinetic_ratio, 1e-6);
    EXPECT_NE(c.reason.find("kinetic"), std::string::npos);
  }
  // 4. every particle a rattler (dilute): no network, fails
  {
    const Snapshot s = random_overlapping(50, 0, 1.0, 0.05, 2);
    const Certificate c = certify_equilibrium(s);
    EXPECT_FALSE(c.passes);
    EXPECT_FALSE(c.converged);
  }
}

TEST(Certificate, TooSmallMaxStepIsReported) {
  // a max Newton step far below the needed correction: KINSOL must stop, not pass
  const double delta = 0.02 * kR;
  const Snapshot s = perturbed(fcc_lattice(3, kR, delta), 0.2 * delta, 7);
  CertificateOptions o;
  o.newton.max_step = 1e-4;
  o.newton.max_iterations = 20;
  const Certificate c = certify_equilibrium(s, o);
  EXPECT_FALSE(c.converged);
  EXPECT_FALSE(c.passes);
  EXPECT_LT(c.kinsol_flag, 0);
  std::printf("max_step 1e-4: %s\n", c.kinsol_flag_name.c_str());
}

TEST(Fire, RelaxesRandomPacking) {
  System sys(random_overlapping(100, 100, 0.7, 0.70, 11));
  sys.time = 1.25;
  sys.box.set_isotropic_strain_rate(-3.0);
  const double e0 = (sys.compute_forces(), sys.stats().potential);
  FireOptions fo;
  fo.residual_tol = 1e-9;
  const FireResult r = fire_relax(sys, fo);
  ASSERT_TRUE(r.converged);
  EXPECT_LT(r.residual, 1e-9);
  EXPECT_LT(r.potential, 0.1 * e0);
  EXPECT_GT(r.potential, 0.0);  // jammed at nu = 0.70
  // the System's material, strain rate and clock are untouched; velocities are zero
  EXPECT_EQ(sys.material.viscosity, 1.0);
  EXPECT_EQ(sys.material.background_viscosity, 0.1);
  EXPECT_EQ(sys.box.strain_rate().x, -3.0);
  EXPECT_EQ(sys.time, 1.25);
  EXPECT_EQ(sys.kinetic_energy(), 0.0);
  // the residual is what the function says it is
  const ForceResidual fr = elastic_force_residual(sys);
  EXPECT_NEAR(fr.ratio(), r.residual, 1e-3 * r.residual);
  std::printf("FIRE N=200 nu=0.70 to 1e-9: %lld steps, %lld restarts, %.3f s\n", (long long)r.steps,
              (long long)r.restarts, r.seconds);
}

TEST(Fire, StopsAtMaxSteps) {
  System sys(random_overlapping(100, 100, 0.7, 0.70, 11));
  FireOptions fo;
  fo.max_steps = 10;
  const FireResult r = fire_relax(sys, fo);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.steps, 10);
  EXPECT_GT(r.residual, 1e-6);
}

// Timing at the paper's size (1050 particles); run with --gtest_also_run_disabled_tests.
TEST(Certificate, DISABLED_Timing1050) {
  const auto t0 = std::chrono::steady_clock::now();
  System sys(random_overlapping(1000, 50, 1.0, 0.70, 21));
  FireOptions fo;
  fo.residual_tol = 1e-8;
  const FireResult fr = fire_relax(sys, fo);
  const double tf = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(fr.converged);
  const Snapshot s = sys.snapshot();
  const Certificate c = certify_equilibrium(s);
  EXPECT_TRUE(c.passes) << c.reason;
  const BulkModulus K = linear_bulk_modulus(s);
  std::printf("N=1050 nu=0.70: FIRE to 1e-8 %lld steps %.2f s; certificate %ld iterations %.4f s (passes=%d); "
              "linear K %.5f in %.4f s\n",
              (long long)fr.steps, tf, c.iterations, c.seconds, int(c.passes), K.K, K.seconds);
}
