// What a run records, checked against an independent computation on the files it leaves:
// relax_force_ratio is the residual FIRE's stopping test used, the beta -> 1 state is the
// relaxed A-only packing and K_beta1 its K, protocol.mass_scaling takes effect; and the run
// directory's rules: a changed configuration names its keys, a failed start leaves nothing,
// a directory in use is refused, a finished run is left untouched, invalid checkpoints are
// recomputed.
#include <gtest/gtest.h>
#include <sys/file.h>
#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "granmix/snapshot_hdf5.hpp"
#include "granmix/fire.hpp"
#include "granmix/linear_response.hpp"
#include "granmix/mixture.hpp"
#include "granmix/protocol.hpp"
#include "granmix/run.hpp"
#include "support/small_run.hpp"

using namespace granmix;
using granmix::testing::fresh_temp_dir;
using granmix::testing::small_run_config;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

json without_timings(json row) {
  for (auto it = row.begin(); it != row.end();)
    if (it.key().find("seconds") != std::string::npos) it = row.erase(it);
    else ++it;
  return row;
}

RunOptions quiet() {
  RunOptions o;
  o.progress = false;
  return o;
}

/// One small run with the beta -> 1 state, shared by the tests that read its files.
class FinishedRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // per process: ctest -j runs each test of the suite in its own process at once
    dir_ = new fs::path(fresh_temp_dir("granmix_test_run_checks_" + std::to_string(::getpid())));
    cfg_ = new RunConfig(small_run_config());
    cfg_->protocol.remove_fines_state = true;
    rows_ = new std::vector<json>(run_protocol(*cfg_, dir_->string(), quiet()));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete cfg_;
    delete rows_;
  }
  static fs::path* dir_;
  static RunConfig* cfg_;
  static std::vector<json>* rows_;
};
fs::path* FinishedRun::dir_ = nullptr;
RunConfig* FinishedRun::cfg_ = nullptr;
std::vector<json>* FinishedRun::rows_ = nullptr;

}  // namespace

TEST_F(FinishedRun, RelaxForceRatioIsTheResidualFireStoppedOn) {
  const json& row = rows_->at(0);
  ASSERT_TRUE(row["relax_converged"].get<bool>());
  // the same relaxation of the captured state, done here: FIRE's own residual
  const Snapshot captured = read_snapshot((*dir_ / "checkpoint" / "unload_nu0.8000.h5").string());
  System sys = make_stage_system(*cfg_, captured);
  const auto& P = cfg_->protocol;
  const double tc = cfg_->material.contact_duration(cfg_->mixture.r_a, cfg_->mixture.r_a);
  FireOptions fo;
  fo.residual_tol = P.relax_force_tol;
  fo.max_steps = std::int64_t(P.relax_max_tc * tc / sys.default_time_step(P.dt_fraction));
  fo.dt0 = 0.0;
  const FireResult fr = fire_relax(sys, fo);
  ASSERT_TRUE(fr.converged);
  EXPECT_EQ(row["relax_force_ratio"].get<double>(), fr.residual);
  EXPECT_EQ(row["relax_steps"].get<std::int64_t>(), fr.steps);
  EXPECT_LT(row["relax_force_ratio"].get<double>(), P.relax_force_tol);
  // the non-rattler residual is recorded beside it
  EXPECT_EQ(row["relax_force_ratio_non_rattlers"].get<double>(), static_residual(sys).max_force_ratio);
  EXPECT_TRUE(row.contains("relax_perturb_force_ratio_non_rattlers"));
  EXPECT_LT(row["relax_perturb_force_ratio"].get<double>(), P.relax_force_tol);
}

TEST_F(FinishedRun, BetaOneStateIsTheRelaxedAOnlyPackingAndKBeta1ItsK) {
  const json& row = rows_->at(0);
  const Snapshot a_only = read_snapshot((*dir_ / "beta1_nu0.8000.h5").string());
  const Snapshot mixture = read_snapshot((*dir_ / "state_nu0.8000.h5").string());
  ASSERT_EQ(a_only.size(), std::size_t(cfg_->mixture.n_a));
  for (auto sp : a_only.species) ASSERT_EQ(sp, kSpeciesA) << "no B in the A-only state";
  EXPECT_EQ(a_only.box.lengths().x, mixture.box.lengths().x) << "the same box";
  // nu_beta1 is its volume fraction: nu / (1 + phi) of the mixture
  double vs = 0;
  for (double r : a_only.radius) vs += 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_NEAR(row["nu_beta1"].get<double>(), vs / a_only.box.volume(), 1e-12);
  EXPECT_NEAR(row["nu_beta1"].get<double>(), row["nu"].get<double>() / (1 + cfg_->mixture.phi), 1e-9);
  // it was relaxed (not the mixture's positions with B taken out)
  bool moved = false;
  for (std::size_t i = 0, k = 0; i < mixture.size(); ++i)
    if (mixture.species[i] == kSpeciesA) moved |= mixture.position[i].x != a_only.position[k++].x;
  EXPECT_TRUE(moved);
  // K_beta1 is the K of that state, computed here independently: the linear response exactly,
  // the perturbation by the same relative step dnu / nu as the mixture's
  LinearResponseOptions lo;
  lo.detector = cfg_->protocol.detector;
  const BulkModulus lk = linear_bulk_modulus(a_only, lo);
  ASSERT_TRUE(lk.ok);
  EXPECT_EQ(row["K_beta1_linear"].get<double>(), lk.K);
  RunConfig c = *cfg_;
  c.protocol.dnu = cfg_->protocol.dnu / 0.80 * row["nu_beta1"].get<double>();
  const json cols = bulk_modulus_columns(c, a_only);
  EXPECT_NEAR(row["K_beta1_perturbation"].get<double>(), cols["K_perturbation"].get<double>(),
              1e-6 * std::abs(cols["K_perturbation"].get<double>()));
  EXPECT_EQ(row["K_beta1"], row["K_beta1_perturbation"]) << "K_beta1 by protocol.bulk_modulus";
  EXPECT_EQ(row["K_beta1_method"], "perturbation");
  // and it differs from the mixture's K (the fines carry load at nu = 0.80)
  EXPECT_GT(std::abs(row["K_beta1"].get<double>() - row["K"].get<double>()), 1e-3);
}

TEST_F(FinishedRun, AFinishedRunIsLeftUntouched) {
  const std::string info = slurp(*dir_ / "run.json"), table = slurp(*dir_ / "states.csv");
  const auto t = fs::last_write_time(*dir_ / "run.json");
  const auto again = run_protocol(*cfg_, dir_->string(), quiet());
  EXPECT_EQ(slurp(*dir_ / "run.json"), info) << "run.json keeps its timings";
  EXPECT_EQ(fs::last_write_time(*dir_ / "run.json"), t);
  EXPECT_EQ(slurp(*dir_ / "states.csv"), table);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0]["K"], rows_->at(0)["K"]);
  EXPECT_GT(json::parse(info)["timings_s"]["load_unload_s"].get<double>(), 0.0);
}

TEST_F(FinishedRun, ADifferentConfigurationIsRefusedNamingTheKeys) {
  RunConfig other = *cfg_;
  other.mixture.seed = 2;
  other.material.stiffness *= 2;
  try {
    run_protocol(other, dir_->string(), quiet());
    FAIL() << "a different configuration was accepted";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("mixture.seed: 1 -> 2"), std::string::npos) << m;
    EXPECT_NE(m.find("material.stiffness: 5e+08 -> 1e+09"), std::string::npos) << m;
    EXPECT_EQ(m.find("mixture.n_a"), std::string::npos) << "only the differing keys: " << m;
  }
}

TEST_F(FinishedRun, ADirectoryInUseIsRefusedNamingThePid) {
  const int fd = ::open((*dir_ / ".lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  const std::string me = std::to_string(::getpid()) + "\n";
  ASSERT_EQ(::ftruncate(fd, 0), 0);
  ASSERT_EQ(::pwrite(fd, me.data(), me.size(), 0), ssize_t(me.size()));
  const auto t = fs::last_write_time(*dir_ / "run.json");
  try {
    run_protocol(*cfg_, dir_->string(), quiet());
    ADD_FAILURE() << "a locked directory was used";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is in use by pid " + std::to_string(::getpid())), std::string::npos)
        << e.what();
  }
  ::close(fd);
  EXPECT_EQ(fs::last_write_time(*dir_ / "run.json"), t);
}

TEST_F(FinishedRun, InvalidStateFilesAreComputedAgainAndKeptAside) {
  const fs::path copy = fresh_temp_dir("granmix_test_run_checks_invalid_" + std::to_string(::getpid()));
  fs::copy(*dir_, copy, fs::copy_options::recursive);
  const json original = without_timings(json::parse(slurp(*dir_ / "state_nu0.8000.json")));
  for (const std::string bad : {"{}", "[1, 2]", "{\"nu\": 0.8", ""}) {
    std::ofstream(copy / "state_nu0.8000.json") << bad;
    const auto rows = run_protocol(*cfg_, copy.string(), quiet());
    ASSERT_EQ(rows.size(), 1u) << bad;
    EXPECT_EQ(without_timings(rows[0]).dump(), without_timings(rows_->at(0)).dump()) << bad;
    EXPECT_EQ(without_timings(json::parse(slurp(copy / "state_nu0.8000.json"))), original) << bad;
  }
  // the row of another state (nu does not match the file's tag), or of another mixture
  json wrong = original;
  wrong["nu_nominal"] = 0.78;
  std::ofstream(copy / "state_nu0.8000.json") << wrong.dump();
  run_protocol(*cfg_, copy.string(), quiet());
  EXPECT_EQ(without_timings(json::parse(slurp(copy / "state_nu0.8000.json"))), original);
  wrong = original;
  wrong["N_B_total"] = 7;
  std::ofstream(copy / "state_nu0.8000.json") << wrong.dump();
  run_protocol(*cfg_, copy.string(), quiet());
  EXPECT_EQ(without_timings(json::parse(slurp(copy / "state_nu0.8000.json"))), original);
  // every invalid file was moved aside, none deleted
  int aside = 0;
  for (const auto& e : fs::directory_iterator(copy))
    aside += e.path().filename().string().rfind("state_nu0.8000.json.invalid-", 0) == 0;
  EXPECT_EQ(aside, 6);
  fs::remove_all(copy);
}

TEST(RunDirectory, AFailedStartLeavesNothingAndALaterStartIsNotBlocked) {
  const fs::path dir = fresh_temp_dir("granmix_test_failed_start");
  RunConfig c = small_run_config();
  c.protocol.accept_polished = true;  // refused without a certifier
  EXPECT_THROW(run_protocol(c, dir.string(), quiet()), std::runtime_error);
  EXPECT_FALSE(fs::exists(dir)) << "a failed start leaves no directory";
  // a directory holding only the config.toml of a start that computed nothing (another
  // configuration) is no run: a start takes it over
  fs::create_directories(dir);
  RunConfig old = small_run_config();
  old.mixture.seed = 9;
  std::ofstream(dir / "config.toml") << to_toml(old);
  c.protocol.accept_polished = false;
  EXPECT_EQ(run_protocol(c, dir.string(), quiet()).size(), 1u);
  EXPECT_NE(slurp(dir / "config.toml").find("seed = 1\n"), std::string::npos);
  fs::remove_all(dir);
}

TEST(RunDirectory, MassScalingScalesTheFinesInTheStagesAndChangesTheRunLittle) {
  MixtureConfig m;
  m.n_a = 100;
  m.n_b = 40;
  const Snapshot gas = make_random_gas(m, Material{}, 0.3, 0.1);
  RunConfig c = small_run_config();
  c.protocol.mass_scaling = 4;
  const System scaled = make_stage_system(c, gas);
  c.protocol.mass_scaling = 1;
  const System plain = make_stage_system(c, gas);
  for (std::size_t i = 0; i < scaled.particles.size(); ++i) {
    const double ratio = plain.particles.inv_mass[i] / scaled.particles.inv_mass[i];
    if (scaled.particles.species[i] == kSpeciesB) ASSERT_DOUBLE_EQ(ratio, 4.0) << i;
    else ASSERT_EQ(ratio, 1.0) << i;
  }
  // in a run: the heavier fines change the trajectory (another packing), not the physics
  std::vector<json> rows;
  for (double ms : {1.0, 4.0}) {
    const fs::path dir = fresh_temp_dir("granmix_test_mass_scaling");
    RunConfig rc = small_run_config("bulk_modulus_crosscheck = false\nmass_scaling = " + std::to_string(ms) + "\n");
    rows.push_back(run_protocol(rc, dir.string(), quiet()).at(0));
    fs::remove_all(dir);
  }
  EXPECT_NE(rows[0]["K"].get<double>(), rows[1]["K"].get<double>()) << "mass_scaling had no effect";
  EXPECT_NE(rows[0]["nu_c"].get<double>(), rows[1]["nu_c"].get<double>());
  EXPECT_NEAR(rows[1]["K"].get<double>() / rows[0]["K"].get<double>(), 1.0, 0.1);
  EXPECT_NEAR(rows[1]["C_star"].get<double>(), rows[0]["C_star"].get<double>(), 0.5);
  EXPECT_NEAR(rows[1]["nu_c"].get<double>(), rows[0]["nu_c"].get<double>(), 0.01);
}

TEST(RunDirectory, ANanNuCIsWarnedAboutAndExplainedInTheRow) {
  // loading and unloading faster than the p-V sampling interval: no unloading sample, so
  // nu_c cannot be read off; the states are still valid and the run goes on
  const fs::path dir = fresh_temp_dir("granmix_test_nan_nu_c");
  const RunConfig c = small_run_config("strain_rate_tc = 0.09\nprep_rate_tc = 0.09\nbulk_modulus_crosscheck = false\n");
  ::testing::internal::CaptureStderr();
  const auto rows = run_protocol(c, dir.string(), quiet());
  const std::string err = ::testing::internal::GetCapturedStderr();
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_TRUE(rows[0]["nu_c"].is_null() || std::isnan(rows[0]["nu_c"].get<double>()));
  EXPECT_NE(err.find("nu_c is NaN"), std::string::npos) << err;
  EXPECT_NE(err.find("pv_every_tc"), std::string::npos) << err;
  ASSERT_TRUE(rows[0].contains("nu_c_note"));
  EXPECT_NE(rows[0]["nu_c_note"].get<std::string>().find("no sample of the unloading"), std::string::npos);
  const json info = json::parse(slurp(dir / "run.json"));
  EXPECT_EQ(info["unloading"]["nu_c_note"], rows[0]["nu_c_note"]);
  EXPECT_NE(slurp(dir / "states.csv").find("nu_c_note"), std::string::npos);
  EXPECT_GT(rows[0]["K"].get<double>(), 0.0) << "the state itself is fine";
  fs::remove_all(dir);
}
