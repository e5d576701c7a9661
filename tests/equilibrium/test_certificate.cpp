// KINSOL equilibrium certificate: returns a perturbed lattice to the lattice, certifies a
// relaxed packing, refuses non-static states; FIRE relaxation.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "eq_helpers.hpp"
#include "granmix/kinsol_certificate.hpp"
#include "granmix/fire.hpp"
#include "granmix/detector.hpp"
#include "granmix/linear_response.hpp"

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

TEST(Certificate, KluAndMatrixFreePcgAgree) {
  // the matrix-free J v of the PCG path against the assembled Jacobian of the KLU path: both
  // must reach the same solution, the PCG one in a few inexact Newton iterations
  const double delta = 0.02 * kR;
  const Snapshot s = perturbed(fcc_lattice(3, kR, delta, 1), 0.1 * delta, 13);
  const ContactNetwork net = build_contact_network(s);
  NewtonOptions a, b;
  a.linear_solver = "klu";
  b.linear_solver = "pcg";
  const NewtonResult ra = solve_force_balance(net, a), rb = solve_force_balance(net, b);
  ASSERT_TRUE(ra.converged) << ra.flag_name;
  ASSERT_TRUE(rb.converged) << rb.flag_name << " " << rb.message;
  EXPECT_EQ(ra.linear_solver, "klu");
  EXPECT_EQ(rb.linear_solver, "pcg");
  EXPECT_LE(rb.iterations, 8);
  double d = 0.0;
  for (std::size_t p = 0; p < net.size(); ++p) d = std::max(d, norm(ra.u[p] - rb.u[p]));
  EXPECT_LT(d, 1e-9 * delta);
  // and on a disordered packing
  const ContactNetwork jn = build_contact_network(jammed_packing(100, 100, 0.7, 0.70, 11, 1e-6, false));
  const NewtonResult ja = solve_force_balance(jn, a), jb = solve_force_balance(jn, b);
  ASSERT_TRUE(ja.converged && jb.converged) << ja.flag_name << " " << jb.flag_name;
  d = 0.0;
  for (std::size_t p = 0; p < jn.size(); ++p) d = std::max(d, norm(ja.u[p] - jb.u[p]));
  EXPECT_LT(d, 1e-6 * jn.mean_overlap());
  std::printf("KLU %ld / PCG %ld Newton iterations (%ld CG iterations) on a packing relaxed to 1e-6\n", ja.iterations,
              jb.iterations, jb.linear_iterations);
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

TEST(Fire, ReportsUnjammedPacking) {
  // below jamming (nu = 0.45) the overlaps vanish: FIRE says so instead of chasing a residual
  System sys(random_overlapping(100, 100, 0.7, 0.45, 11));
  const FireResult r = fire_relax(sys);
  EXPECT_FALSE(r.converged);
  EXPECT_TRUE(r.unjammed);
  EXPECT_LT(r.steps, 200000);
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

// Timings at the paper's sizes; run with --gtest_also_run_disabled_tests. Prints, per state:
// FIRE from random positions, the certificate with KLU and with PCG, the linear-response K with
// CG and LDLT, and the paper's perturbation K (compress by d nu = 1.5e-4, FIRE to 1e-9).
namespace {
void timing_case(int n_a, int n_b, double nu, bool with_ldlt) {
  using clock = std::chrono::steady_clock;
  auto secs = [](clock::time_point a) { return std::chrono::duration<double>(clock::now() - a).count(); };
  const double ratio = n_b > 0 ? std::cbrt(0.05 * 1000.0 / n_b) : 1.0;  // spec.md: Phi = 0.05
  for (bool uniform : {false, true}) {
    System sys(random_overlapping(n_a, n_b, ratio, nu, 21));
    FireOptions fo;
    fo.residual_tol = 1e-9;
    fo.uniform_mass = uniform;
    const FireResult fr = fire_relax(sys, fo);
    std::printf("N_A=%d N_B=%d (r_B/r_A=%.3f) nu=%.2f: FIRE (uniform_mass=%d) to 1e-9: %lld steps, %.2f s, converged=%d\n",
                n_a, n_b, ratio, nu, int(uniform), (long long)fr.steps, fr.seconds, int(fr.converged));
    if (!uniform) continue;
    ASSERT_TRUE(fr.converged);
    const Snapshot s = sys.snapshot();
    for (const char* ls : {"klu", "pcg"}) {
      CertificateOptions co;
      co.newton.linear_solver = ls;
      const Certificate c = certify_equilibrium(s, co);
      std::printf("  certificate (%s): passes=%d, %ld iterations, residual %.1e -> %.1e, correction %.1e, %zu non-rattlers, %.3f s\n",
                  ls, int(c.passes), c.iterations, c.residual_before, c.residual_after, c.correction, c.non_rattlers,
                  c.seconds);
      EXPECT_TRUE(c.passes) << c.reason;
    }
    for (const char* sv : {"cg", "ldlt"}) {
      if (std::string(sv) == "ldlt" && !with_ldlt) continue;
      LinearResponseOptions lo;
      lo.solver = sv;
      const auto t0 = clock::now();
      const BulkModulus K = linear_bulk_modulus(s, lo);
      std::printf("  linear K (%s): %.6f (AA %.4f AB %.4f BB %.4f, affine %.4f), %.3f s incl. network\n", sv, K.K,
                  K.K_part[0], K.K_part[1], K.K_part[2], K.K_affine, secs(t0));
    }
    const double dnu = 1.5e-4;
    const auto t0 = clock::now();
    System pert(s);
    const double f = std::cbrt(nu / (nu + dnu));
    pert.scale_box({f, f, f});
    const double P0 = (elastic_force_residual(sys), sys.compute_forces(), sys.pressure());
    const FireResult pr = fire_relax(pert, fo);
    const double rA = reference_radius_A(s.radius, s.species);
    const double Kp = 2 * rA / s.material.stiffness * nu * (pert.pressure() - P0) / dnu;
    std::printf("  perturbation K (one-sided, d nu = %.1e): %.6f, FIRE %lld steps, %.3f s\n", dnu, Kp,
                (long long)pr.steps, secs(t0));
  }
}
}  // namespace

TEST(Certificate, DISABLED_Timing1050) { timing_case(1050, 0, 0.70, true); }
TEST(Certificate, DISABLED_Timing1000A4000B) { timing_case(1000, 4000, 0.75, false); }

TEST(Certificate, RattlerContactsEnterTheBalanceAsFixedLoads) {
  // FIRE balances every particle with all its contacts, rattlers included; here a rattler
  // presses on a non-rattler with 6e-7 <|f_c|>, six times FIRE's tolerance (1e-7)
  const Snapshot s = jammed_packing(100, 200, 0.3, 0.70, 2, 1e-7, false);
  CertificateOptions o;
  o.residual_tol = 2e-7;  // twice what FIRE reached, below the rattler load
  const Certificate with = certify_equilibrium(s, o);
  o.newton.rattler_loads = false;
  const Certificate without = certify_equilibrium(s, o);
  ASSERT_GT(with.rattler_load, 4e-7);  // the premise of the test
  EXPECT_TRUE(with.passes) << with.reason;
  EXPECT_LT(with.residual_before, 1e-7);
  EXPECT_LT(with.residual_after, 1e-10);
  EXPECT_LT(with.rattler_load_mean, 1e-3 * with.rattler_load);
  EXPECT_EQ(with.attributes().at("eq_rattler_load"), with.rattler_load);
  // without the loads the same state looks unbalanced by about the rattler load
  EXPECT_FALSE(without.passes);
  EXPECT_NE(without.reason.find("force residual"), std::string::npos) << without.reason;
  EXPECT_GT(without.residual_before, 0.8 * with.rattler_load);
  EXPECT_EQ(without.rattler_load, 0.0);

  // the input residual with the loads is the full contact law's: the engine's elastic forces
  // on the non-rattlers (a wrong sign of the loads would double the force instead)
  const ContactNetwork net = build_contact_network(s);
  System sys(s);
  elastic_force_residual(sys);  // leaves the elastic forces in sys.particles.force
  double fmax = 0.0;
  for (std::size_t k = 0; k < sys.particles.size(); ++k)
    if (net.local[std::size_t(sys.particles.id[k])] >= 0) fmax = std::max(fmax, norm(sys.particles.force[k]));
  EXPECT_NEAR(with.residual_before, fmax / with.mean_force, 1e-3 * with.residual_before);

  // genuinely unbalanced: push the rattler of the largest rattler contact into its non-rattler
  // neighbour by 0.1 <delta>; the neighbour now carries ~0.1 <|f_c|> more and the state fails
  {
    std::vector<Vec3> xw(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) xw[i] = s.box.wrap(s.position[i]);
    auto det = make_detector("hgrid");
    Contact best{0, 0, 0.0};
    for (const auto& ct : find_contacts(*det, s.box, xw, s.radius))
      if ((net.local[ct.i] < 0) != (net.local[ct.j] < 0) && ct.overlap > best.overlap) best = ct;
    ASSERT_GT(best.overlap, 0.0);
    const std::uint32_t rat = net.local[best.i] < 0 ? best.i : best.j, other = rat == best.i ? best.j : best.i;
    const Vec3 d = s.box.minimum_image(xw[other] - xw[rat]);
    Snapshot pushed = s;
    pushed.position[rat] = xw[rat] + (0.1 * with.mean_overlap / norm(d)) * d;
    CertificateOptions o2;
    const Certificate c = certify_equilibrium(pushed, o2);
    EXPECT_FALSE(c.passes);
    EXPECT_GT(c.residual_before, 0.05);
    EXPECT_NE(c.reason.find("force residual"), std::string::npos) << c.reason;
    EXPECT_GT(c.rattler_load, 0.05);
  }
}
