// The bulk-modulus method choice (protocol.bulk_modulus) and protocol.accept_polished, as the
// runner applies them (src/protocol/bulk_modulus.cpp, certify_policy.cpp; docs/equilibrium.md
// section 8).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "granmix/snapshot_hdf5.hpp"
#include "granmix/fire.hpp"
#include "granmix/linear_response.hpp"
#include "granmix/run.hpp"
#include "support/small_run.hpp"
#include "support/packing.hpp"

using namespace granmix;
namespace fs = std::filesystem;

namespace {

/// 150 A + 150 B (r_B/r_A = 0.7) at nu = 0.75 from random overlapping positions, FIRE to 1e-9.
Snapshot relaxed_packing() {
  granmix::testing::PackingSpec spec;
  spec.n_a = 150;
  spec.n_b = 150;
  spec.size_ratio = 0.7;
  spec.nu = 0.75;
  spec.seed = 5;
  Snapshot s = granmix::testing::random_packing(spec);
  System sys(s);
  FireOptions fo;
  fo.residual_tol = 1e-9;
  EXPECT_TRUE(fire_relax(sys, fo).converged);
  return sys.snapshot();
}

RunConfig with_method(const std::string& method, bool crosscheck) {
  return parse_config("[protocol]\nbulk_modulus = \"" + method + "\"\nbulk_modulus_crosscheck = " +
                      (crosscheck ? "true" : "false") + "\n");
}

double num(const nlohmann::json& j, const char* k) { return j.at(k).get<double>(); }

}  // namespace

TEST(BulkModulus, ColumnKIsTheChosenMethodAndKMethodNamesIt) {
  const Snapshot s = relaxed_packing();
  const BulkModulus ref = linear_bulk_modulus(s);
  ASSERT_TRUE(ref.ok);

  const auto lin = bulk_modulus_columns(with_method("linear", false), s);
  EXPECT_EQ(lin.at("K_method"), "linear");
  EXPECT_EQ(num(lin, "K"), ref.K);  // the same computation, not a re-derivation
  EXPECT_EQ(num(lin, "K_linear"), ref.K);
  EXPECT_EQ(num(lin, "K_AA"), ref.K_part[0]);
  EXPECT_EQ(num(lin, "K_AB"), ref.K_part[1]);
  EXPECT_EQ(num(lin, "K_BB"), ref.K_part[2]);
  EXPECT_GT(num(lin, "K_linear_seconds"), 0.0);
  EXPECT_FALSE(lin.contains("K_perturbation"));  // the perturbation is not paid for
  EXPECT_FALSE(lin.contains("relax_perturb_converged"));

  const auto pert = bulk_modulus_columns(with_method("perturbation", false), s);
  EXPECT_EQ(pert.at("K_method"), "perturbation");
  EXPECT_FALSE(pert.contains("K_linear"));
  EXPECT_EQ(num(pert, "K"), num(pert, "K_perturbation"));
  EXPECT_EQ(num(pert, "K_AB"), num(pert, "K_perturbation_AB"));
  EXPECT_NEAR(num(pert, "K_perturbation"),
              num(pert, "K_perturbation_AA") + num(pert, "K_perturbation_AB") + num(pert, "K_perturbation_BB"),
              1e-12);
  EXPECT_TRUE(pert.at("relax_perturb_converged").get<bool>());
  EXPECT_TRUE(pert.at("K_perturbation_ok").get<bool>());
  EXPECT_GT(num(pert, "K_perturbation_seconds"), 0.0);
  // the paper's finite step against the exact linear response of the same state (one-sided,
  // d nu = 1.5e-4, FIRE to 1e-6: docs/equilibrium.md section 7 finds ~1e-2 at worst)
  EXPECT_NEAR(num(pert, "K") / ref.K, 1.0, 2e-2);
  for (const char* t : {"K_AA", "K_AB", "K_BB"})
    EXPECT_NEAR(num(pert, t), num(lin, t), 2e-2 * ref.K) << t;

  // crosscheck: both methods' own columns, K still the chosen one
  const auto both = bulk_modulus_columns(with_method("perturbation", true), s);
  EXPECT_EQ(both.at("K_method"), "perturbation");
  EXPECT_EQ(num(both, "K"), num(both, "K_perturbation"));
  EXPECT_EQ(num(both, "K_linear"), ref.K);
  EXPECT_EQ(num(both, "K_perturbation"), num(pert, "K_perturbation"));  // deterministic
}

TEST(BulkModulus, AFailedMethodFallsBackToTheOtherAndSaysSo) {
  // the perturbed relaxation cannot converge in no time: K is the linear one
  const Snapshot s = relaxed_packing();
  RunConfig c = with_method("perturbation", false);
  c.protocol.relax_max_tc = 1e-6;
  const auto f = bulk_modulus_columns(c, s);
  EXPECT_FALSE(f.at("K_perturbation_ok").get<bool>());
  EXPECT_EQ(f.at("K_method"), "linear");
  EXPECT_EQ(num(f, "K"), num(f, "K_linear"));
  EXPECT_EQ(num(f, "K_BB"), num(f, "K_linear_BB"));
}

namespace {

struct FakeCertifier {
  bool contacts_change = false;                 // make the polish unacceptable
  std::vector<std::vector<Vec3>> seen;          // positions of each call
  std::vector<bool> wanted;                     // want_polished of each call
  static Vec3 shift(std::size_t i) { return {1e-12 * double(i % 7 + 1), -2e-12, 3e-12 * double(i % 3)}; }
  RunOptions::Certifier hook() {
    return [this](const Snapshot& s, bool want_polished) {
      seen.push_back(s.position);
      wanted.push_back(want_polished);
      CertifyResult r;
      const bool first = seen.size() == 1;
      r.columns = {{"eq_passes", first ? 0.0 : 1.0}, {"eq_converged", 1.0},
                   {"eq_contacts_opened", contacts_change ? 1.0 : 0.0}, {"eq_contacts_closed", 0.0},
                   {"eq_residual_before", first ? 5e-7 : 1e-12}};
      if (want_polished)
        for (std::size_t i = 0; i < s.size(); ++i) r.polished.push_back(s.position[i] + shift(i));
      return r;
    };
  }
};

double max_distance(const Box& box, const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, norm(box.minimum_image(a[i] - b[i])));
  return m;
}

}  // namespace

TEST(BulkModulus, AcceptPolishedReplacesTheRelaxedPositionsOnlyWhenThePolishIsClean) {
  const fs::path dir = granmix::testing::fresh_temp_dir("granmix_test_accept_polished");
  const RunConfig c = granmix::testing::small_run_config("accept_polished = true\n");
  // without a certificate (a build without SUNDIALS) the option is refused, naming it
  try {
    RunOptions none;
    none.progress = false;
    run_protocol(c, dir.string(), none);
    FAIL() << "accept_polished without a certifier ran";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("protocol.accept_polished"), std::string::npos) << e.what();
  }
  const fs::path state = dir / "state_nu0.8000.h5";
  {
    FakeCertifier fake;
    RunOptions ro;
    ro.progress = false;
    ro.certify = fake.hook();
    const auto row = run_protocol(c, dir.string(), ro).at(0);
    ASSERT_EQ(fake.seen.size(), 2u);  // the relaxed state (asking for the polish), then the kept one
    EXPECT_TRUE(fake.wanted[0]);
    EXPECT_FALSE(fake.wanted[1]);
    const Snapshot kept = read_snapshot(state.string());
    std::vector<Vec3> expect = fake.seen[0];
    for (std::size_t i = 0; i < expect.size(); ++i) expect[i] += FakeCertifier::shift(i);
    EXPECT_LT(max_distance(kept.box, fake.seen[1], expect), 1e-18);
    EXPECT_LT(max_distance(kept.box, kept.position, expect), 1e-15);
    EXPECT_GT(max_distance(kept.box, kept.position, fake.seen[0]), 1e-12);  // really moved
    EXPECT_TRUE(row.at("polish_accepted").get<bool>());
    EXPECT_EQ(row.at("polish_passes").get<double>(), 0.0);       // the relaxed state's certificate ...
    EXPECT_EQ(row.at("polish_residual_before").get<double>(), 5e-7);
    EXPECT_EQ(row.at("eq_passes").get<double>(), 1.0);           // ... and the kept state's
    EXPECT_EQ(row.at("eq_residual_before").get<double>(), 1e-12);
    // K is measured on the kept state
    EXPECT_NEAR(row.at("K_linear").get<double>(), linear_bulk_modulus(kept).K, 1e-12);
  }
  // a polish that opens or closes a contact is refused: the relaxed positions stay
  fs::remove(state);
  fs::remove(dir / "state_nu0.8000.json");
  {
    FakeCertifier fake;
    fake.contacts_change = true;
    RunOptions ro;
    ro.progress = false;
    ro.certify = fake.hook();
    const auto row = run_protocol(c, dir.string(), ro).at(0);
    ASSERT_EQ(fake.seen.size(), 1u);
    EXPECT_FALSE(row.at("polish_accepted").get<bool>());
    EXPECT_NE(row.at("polish_reason").get<std::string>().find("contacts"), std::string::npos);
    const Snapshot kept = read_snapshot(state.string());
    EXPECT_LT(max_distance(kept.box, kept.position, fake.seen[0]), 1e-15);
    EXPECT_EQ(row.at("eq_passes").get<double>(), 0.0);  // the certificate of the state kept
  }
  fs::remove_all(dir);
}

namespace {
/// A certificate that fails (asking to be relaxed further) on its first `fail_times` calls.
struct FailingCertifier {
  int fail_times = 1;
  bool ask_relax_further = true;
  std::vector<Snapshot> seen;
  RunOptions::Certifier hook() {
    return [this](const Snapshot& s, bool) {
      seen.push_back(s);
      const bool fail = int(seen.size()) <= fail_times;
      CertifyResult r;
      r.columns = {{"eq_passes", fail ? 0.0 : 1.0}, {"eq_converged", 1.0}, {"eq_contacts_opened", 0.0},
                   {"eq_contacts_closed", 0.0}, {"eq_residual_before", fail ? 3e-6 : 1e-9}};
      r.relax_further = fail && ask_relax_further;
      return r;
    };
  }
};

double elastic_residual(const Snapshot& s) {
  System sys(s);
  return elastic_force_residual(sys).ratio();
}
}  // namespace

TEST(BulkModulus, AFailedCertificateIsRelaxedFurtherByFireAndCertifiedAgain) {
  const fs::path dir = granmix::testing::fresh_temp_dir("granmix_test_relax_further");
  const RunConfig c = granmix::testing::small_run_config();  // FIRE to relax_force_tol = 1e-6
  const fs::path state = dir / "state_nu0.8000.h5";
  auto run = [&](FailingCertifier& fake, int relax_further) {
    fs::remove_all(dir);
    RunOptions ro;
    ro.progress = false;
    ro.certify = fake.hook();
    ro.relax_further = relax_further;
    return run_protocol(c, dir.string(), ro).at(0);
  };
  // fails once: relaxed further to 1e-7, certified again, passes; the stored state is that one
  {
    FailingCertifier fake;
    const auto row = run(fake, 2);
    ASSERT_EQ(fake.seen.size(), 2u);
    EXPECT_EQ(row.at("eq_attempts").get<int>(), 2);
    EXPECT_GT(row.at("eq_further_steps").get<std::int64_t>(), 0);
    EXPECT_EQ(row.at("eq_passes").get<double>(), 1.0);
    const double r0 = elastic_residual(fake.seen[0]), r1 = elastic_residual(fake.seen[1]);
    EXPECT_LT(r0, 1e-6);
    EXPECT_GT(r0, 1e-7);  // FIRE stopped just below 1e-6 ...
    EXPECT_LT(r1, 1e-7);  // ... and the further relaxation reached 10x tighter
    const Snapshot kept = read_snapshot(state.string());
    EXPECT_LT(max_distance(kept.box, kept.position, fake.seen[1].position), 1e-15);
    EXPECT_NEAR(row.at("K_linear").get<double>(), linear_bulk_modulus(kept).K, 1e-12);  // measured on it
  }
  // always fails: two further relaxations (1e-7, 1e-8), then reported as failed
  {
    FailingCertifier fake;
    fake.fail_times = 100;
    const auto row = run(fake, 2);
    ASSERT_EQ(fake.seen.size(), 3u);
    EXPECT_EQ(row.at("eq_attempts").get<int>(), 3);
    EXPECT_EQ(row.at("eq_passes").get<double>(), 0.0);
    EXPECT_LT(elastic_residual(fake.seen[2]), 1e-8);
  }
  // a failure that relaxing cannot cure (relax_further not asked), or relax_further = 0: one certificate
  {
    FailingCertifier fake;
    fake.ask_relax_further = false;
    const auto row = run(fake, 2);
    EXPECT_EQ(fake.seen.size(), 1u);
    EXPECT_EQ(row.at("eq_attempts").get<int>(), 1);
    EXPECT_EQ(row.at("eq_further_steps").get<std::int64_t>(), 0);
    EXPECT_EQ(row.at("eq_passes").get<double>(), 0.0);
  }
  {
    FailingCertifier fake;
    const auto row = run(fake, 0);
    EXPECT_EQ(fake.seen.size(), 1u);
    EXPECT_EQ(row.at("eq_attempts").get<int>(), 1);
  }
  fs::remove_all(dir);
}
