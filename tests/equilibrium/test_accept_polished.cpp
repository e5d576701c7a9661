// protocol.accept_polished with the real KINSOL certificate (kinsol_certifier): the state a run
// keeps is the Newton solution, and it passes the certificate. RunOptions::relax_further with it.
#include <gtest/gtest.h>

#include <filesystem>

#include "eq_helpers.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/kinsol_certificate.hpp"
#include "granmix/fire.hpp"
#include "granmix/run.hpp"
#include "support/small_run.hpp"

using namespace granmix;
namespace fs = std::filesystem;

TEST(AcceptPolished, TheRunKeepsTheNewtonSolutionAndItPassesTheCertificate) {
  const fs::path dir = granmix::testing::fresh_temp_dir("granmix_test_accept_polished_kinsol");
  const RunConfig c = granmix::testing::small_run_config("accept_polished = true\n");
  RunOptions ro;
  ro.progress = false;
  ro.certify = kinsol_certifier();
  const auto row = run_protocol(c, dir.string(), ro).at(0);
  ASSERT_TRUE(row.at("polish_accepted").get<bool>()) << row.value("polish_reason", std::string());
  // FIRE stopped just below relax_force_tol = 1e-6; the Newton solve went to ~1e-11
  const double fire_residual = row.at("polish_residual_before").get<double>();
  EXPECT_GT(fire_residual, 1e-9);
  EXPECT_LT(fire_residual, 1e-6);
  EXPECT_LT(row.at("polish_residual_after").get<double>(), 1e-10);
  EXPECT_EQ(row.at("eq_passes").get<double>(), 1.0);
  EXPECT_LT(row.at("eq_residual_before").get<double>(), 1e-10);  // the kept state is the solution

  // independently: the snapshot on disk is that solution, not the FIRE state
  const Snapshot kept = read_snapshot((dir / "state_nu0.8000.h5").string());
  const Certificate cert = certify_equilibrium(kept);
  EXPECT_TRUE(cert.passes) << cert.reason;
  EXPECT_LT(cert.residual_before, 1e-10);
  EXPECT_LE(cert.iterations, 1);
  EXPECT_LT(cert.correction, 1e-6);
  EXPECT_EQ(cert.contacts_opened + cert.contacts_closed, 0u);
  // K and the analysis were measured on it
  EXPECT_NEAR(row.at("K_linear").get<double>(), linear_bulk_modulus(kept).K, 1e-10);
  fs::remove_all(dir);
}

// RunOptions::relax_further with the real certificate: the hook asks for a further relaxation
// only for failures a tighter relaxation can cure, and a run whose certificate is stricter than
// its FIRE tolerance ends with a state relaxed 10x further that passes.
TEST(RelaxFurther, TheKinsolCertifierAsksForItOnlyWhenRelaxingCanCure) {
  const auto hook = kinsol_certifier();
  System loose(eqtest::random_overlapping(100, 100, 0.7, 0.70, 11));
  FireOptions fo;
  fo.residual_tol = 1e-3;
  fire_relax(loose, fo);
  const CertifyResult bad = hook(loose.snapshot(), false);
  EXPECT_EQ(bad.columns.at("eq_passes"), 0.0);
  EXPECT_TRUE(bad.relax_further);  // fails on the residual
  fo.residual_tol = 1e-9;
  fire_relax(loose, fo);
  const CertifyResult good = hook(loose.snapshot(), false);
  EXPECT_EQ(good.columns.at("eq_passes"), 1.0);
  EXPECT_FALSE(good.relax_further);
  Snapshot moving = loose.snapshot();
  moving.velocity.assign(moving.size(), Vec3{1.0, 0.0, 0.0});
  const CertifyResult kin = hook(moving, false);
  EXPECT_EQ(kin.columns.at("eq_passes"), 0.0);
  EXPECT_FALSE(kin.relax_further);  // a kinetic energy is not cured by FIRE's tolerance
}

TEST(RelaxFurther, ARunWhoseStateFailsIsRelaxedTenTimesFurtherAndThenPasses) {
  const fs::path dir = granmix::testing::fresh_temp_dir("granmix_test_relax_further_kinsol");
  const RunConfig c = granmix::testing::small_run_config();  // FIRE to 1e-6
  CertificateOptions co;
  co.residual_tol = 2e-7;  // stricter than the run's FIRE: the first certificate fails
  RunOptions ro;
  ro.progress = false;
  ro.certify = kinsol_certifier(co);
  const auto row = run_protocol(c, dir.string(), ro).at(0);
  EXPECT_GT(row.at("relax_force_ratio").get<double>(), 2e-7);  // FIRE stopped above 2e-7 ...
  EXPECT_EQ(row.at("eq_attempts").get<int>(), 2);               // ... so one further relaxation
  EXPECT_GT(row.at("eq_further_steps").get<std::int64_t>(), 0);
  EXPECT_EQ(row.at("eq_passes").get<double>(), 1.0);
  EXPECT_LT(row.at("eq_residual_before").get<double>(), 1e-7);
  const Snapshot kept = read_snapshot((dir / "state_nu0.8000.h5").string());
  const Certificate cert = certify_equilibrium(kept, co);
  EXPECT_TRUE(cert.passes) << cert.reason;
  EXPECT_NEAR(cert.residual_before, row.at("eq_residual_before").get<double>(), 1e-12);
  fs::remove_all(dir);
}
