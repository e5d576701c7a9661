// protocol.accept_polished with the real KINSOL certificate (kinsol_certifier): the state a run
// keeps is the Newton solution, and it passes the certificate.
#include <gtest/gtest.h>

#include <filesystem>

#include "granmix/equilibrium.hpp"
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
