#include <gtest/gtest.h>

#include <sstream>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "granmix/detector.hpp"
#include "granmix/mixture.hpp"
#include "granmix/protocol.hpp"
#include "granmix/run.hpp"

using namespace granmix;
namespace fs = std::filesystem;

TEST(Mixture, RandomGasHasNoOverlapAndTheRightComposition) {
  MixtureConfig m;
  m.n_a = 200;
  m.n_b = 1500;  // r_B/r_A = (0.05*200/1500)^(1/3) = 0.188
  m.seed = 3;
  const Snapshot s = make_random_gas(m, Material{}, 0.3, 1.0);
  ASSERT_EQ(s.size(), 1700u);
  int na = 0;
  for (auto sp : s.species) na += sp == 0;
  EXPECT_EQ(na, 200);
  const double rb = 1.5e-3 * std::cbrt(0.05 * 200.0 / 1500.0);
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_DOUBLE_EQ(s.radius[i], s.species[i] == 0 ? 1.5e-3 : rb);
  auto det = make_detector("brute");
  EXPECT_TRUE(find_contacts(*det, s.box, s.position, s.radius).empty());
  double vs = 0;
  for (double r : s.radius) vs += 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_NEAR(vs / s.box.volume(), 0.3, 1e-12);
  EXPECT_NEAR(vs, solid_volume(m), 1e-18);
  Vec3 p{};
  double v2 = 0, pabs = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    p += Material{}.mass(s.radius[i]) * s.velocity[i];
    pabs += Material{}.mass(s.radius[i]) * norm(s.velocity[i]);
    v2 += norm2(s.velocity[i]);
  }
  EXPECT_LT(norm(p), 1e-13 * pabs);
  EXPECT_NEAR(std::sqrt(v2 / s.size()), 1.0, 1e-12);
  // reproducible for a seed, different for another
  const Snapshot s2 = make_random_gas(m, Material{}, 0.3, 1.0);
  EXPECT_EQ(s2.position[17].x, s.position[17].x);
  m.seed = 4;
  EXPECT_NE(make_random_gas(m, Material{}, 0.3, 1.0).position[17].x, s.position[17].x);
}

TEST(Mixture, InsertionFailureIsReported) {
  MixtureConfig m;
  m.n_a = 100;
  m.n_b = 5;
  EXPECT_THROW(make_random_gas(m, Material{}, 0.62, 1.0), std::runtime_error);
}

TEST(Driver, DeformLandsExactlyOnTheTargetAndTheStrainRateIsVolumetric) {
  MixtureConfig m;
  m.n_a = 100;
  m.n_b = 5;
  System sys(make_random_gas(m, Material{}, 0.3, 0.1));
  const double tc = sys.material.contact_duration(1.5e-3, 1.5e-3);
  Driver d(sys, sys.default_time_step(), 10 * tc);
  const double rate = 1e-2 / tc;
  const double t0 = sys.time;
  d.deform_to(0.4, rate, "compress");
  EXPECT_NEAR(sys.volume_fraction(), 0.4, 1e-12);
  // ln(V0/V) = rate * t
  EXPECT_NEAR((sys.time - t0) * rate, std::log(0.4 / 0.3), 2 * rate * d.dt());
  d.deform_to(0.35, rate, "expand");
  EXPECT_NEAR(sys.volume_fraction(), 0.35, 1e-12);
}

// The Driver lets velocity Verlet defer its final half kick between steps that nobody samples.
// A Driver whose stepper never defers must give the same trajectory bit for bit, and every
// observer must see the same (synced) states.
namespace {
class NeverDefer final : public Stepper {
 public:
  std::string name() const override { return "never-defer"; }
  void step(System& sys, double dt) override { vv_.step(sys, dt); }
  void reset() override { vv_.reset(); }

 private:
  VelocityVerlet vv_;  // step_and_continue() falls back to step()
};
struct KineticRecorder final : Observer {
  std::vector<double> ke, x0;
  void sample(const System& sys, const std::string&, double) override {
    ke.push_back(sys.kinetic_energy());
    x0.push_back(sys.particles.velocity[0].x);
  }
};
}  // namespace

TEST(Driver, DeferredKicksGiveTheTrajectoryOfPlainStepsAndSyncedSamples) {
  MixtureConfig m;
  m.n_a = 100;
  m.n_b = 300;
  m.r_a = 1.5e-3;
  const Snapshot gas = make_random_gas(m, Material{}, 0.3, 0.1);
  std::vector<std::vector<double>> ke, vx;
  std::vector<Snapshot> final_state;
  for (bool defer : {true, false}) {
    System sys(gas);
    const double tc = sys.material.contact_duration(1.5e-3, 1.5e-3);
    Driver d(sys, sys.default_time_step(), 3 * tc,
             defer ? make_stepper("velocity-verlet") : std::unique_ptr<Stepper>(new NeverDefer));
    KineticRecorder rec;
    d.add_observer(&rec);
    d.deform_to(0.5, 5e-2 / tc, "compress");
    d.run(20 * tc, "run");
    RelaxCriteria c;
    c.max_time = 30 * tc;
    c.check_every = 7 * tc;
    d.relax_damped(c, "relax");
    ke.push_back(rec.ke);
    vx.push_back(rec.x0);
    final_state.push_back(sys.snapshot());
  }
  ASSERT_GT(ke[0].size(), 10u);
  EXPECT_EQ(ke[0], ke[1]);
  EXPECT_EQ(vx[0], vx[1]);
  for (std::size_t i = 0; i < gas.size(); ++i) {
    ASSERT_EQ(final_state[0].position[i].x, final_state[1].position[i].x) << i;
    ASSERT_EQ(final_state[0].velocity[i].y, final_state[1].velocity[i].y) << i;
  }
}

TEST(Driver, UnstableTimeStepStopsWithACauseAndASuggestion) {
  MixtureConfig m;
  m.n_a = 100;
  m.n_b = 5;
  System sys(make_random_gas(m, Material{}, 0.3, 0.1));
  const double tc = sys.material.contact_duration(1.5e-3, 1.5e-3);
  Driver d(sys, 2.0 * tc, 2.0 * tc);  // dt = 2 t_c: far beyond the stability limit
  try {
    d.deform_to(0.75, 1e-2 / tc, "compress");
    FAIL() << "no instability detected";
  } catch (const InstabilityError& e) {
    EXPECT_NE(std::string(e.what()).find("dt"), std::string::npos);
    EXPECT_LT(e.suggested_dt, 2.0 * tc);
    EXPECT_EQ(e.last_good.size(), sys.particles.size());
    for (auto& p : e.last_good.position) EXPECT_TRUE(std::isfinite(p.x));
  }
}

TEST(Run, DampedDynamicsAndFireGiveTheSameStaticState) {
  // the same captured state relaxed both ways: C*, p and K agree (docs/validation.md)
  std::vector<nlohmann::json> got;
  for (const char* method : {"damped", "fire"}) {
    const fs::path dir = fs::temp_directory_path() / (std::string("granmix_test_relax_") + method);
    fs::remove_all(dir);
    RunConfig c = parse_config(std::string("[mixture]\nn_a = 120\nn_b = 6\n[protocol]\nnu_states = [0.78]\n"
                                           "remove_fines_state = false\nrelax_method = \"") + method +
                               "\"\nrelax_force_tol = " + (method[0] == 'd' ? "1e-4" : "1e-6") + "\n");
    got.push_back(run_protocol(c, dir.string(), RunOptions{false, ""}).at(0));
    EXPECT_TRUE(got.back()["relax_converged"].get<bool>()) << method;
    fs::remove_all(dir);
  }
  EXPECT_NEAR(got[0]["C_star"].get<double>(), got[1]["C_star"].get<double>(), 0.02);
  EXPECT_NEAR(got[0]["p"].get<double>() / got[1]["p"].get<double>(), 1.0, 1e-3);
  EXPECT_NEAR(got[0]["K"].get<double>() / got[1]["K"].get<double>(), 1.0, 0.02);
}

TEST(Run, SmallRunEndToEndAndResumeKeepsFinishedWork) {
  const fs::path dir = fs::temp_directory_path() / "granmix_test_run";
  fs::remove_all(dir);
  RunConfig c = parse_config(
      "[mixture]\nn_a = 120\nn_b = 6\n[protocol]\nnu_states = [0.80]\nremove_fines_state = false\n"
      "relax_max_tc = 3000\n");
  const auto rows = run_protocol(c, dir.string(), RunOptions{false, ""});
  ASSERT_EQ(rows.size(), 1u);
  const auto& r = rows[0];
  EXPECT_NEAR(r["nu"].get<double>(), 0.80, 1e-9);
  EXPECT_GT(r["C_star"].get<double>(), 6.0);   // dense, well above isostatic
  EXPECT_GT(r["K"].get<double>(), 0.0);
  EXPECT_NEAR(r["K"].get<double>(), r["K_AA"].get<double>() + r["K_AB"].get<double>() + r["K_BB"].get<double>(), 1e-9);
  // K is the paper's perturbation K by default, and the table says so; the linear one beside it
  EXPECT_EQ(r["K_method"], "perturbation");
  EXPECT_EQ(r["K"].get<double>(), r["K_perturbation"].get<double>());
  EXPECT_NEAR(r["K_linear"].get<double>() / r["K"].get<double>(), 1.0, 0.05);
  EXPECT_GT(r["nu_c"].get<double>(), 0.60);
  EXPECT_LT(r["nu_c"].get<double>(), 0.70);
  for (const char* f : {"states.csv", "pv.csv", "run.json", "config.toml", "state_nu0.8000.h5", "state_nu0.8000.json"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  {
    // run.json records wall and CPU time per stage
    std::ifstream in(dir / "run.json");
    const auto info = nlohmann::json::parse(in);
    EXPECT_GT(info["cpu_timings_s"]["load_unload_s"].get<double>(), 0.0);
    EXPECT_GT(info["timings_s"]["load_unload_s"].get<double>(), 0.0);
    EXPECT_GE(info["cpu_s"].get<double>(), info["cpu_timings_s"]["load_unload_s"].get<double>());
  }
  // a second run with the same config reads the finished state instead of recomputing it
  const auto t0 = fs::last_write_time(dir / "state_nu0.8000.json");
  const auto rows2 = run_protocol(c, dir.string(), RunOptions{false, ""});
  EXPECT_EQ(fs::last_write_time(dir / "state_nu0.8000.json"), t0);
  EXPECT_DOUBLE_EQ(rows2[0]["K"].get<double>(), r["K"].get<double>());
  // a run started by an older build, whose config.toml lacks keys added since (they take
  // their defaults), is the same configuration and resumes
  {
    std::ifstream in(dir / "config.toml");
    std::string text((std::istreambuf_iterator<char>(in)), {}), kept, line;
    std::istringstream ls(text);
    while (std::getline(ls, line))
      if (line.rfind("accept_polished", 0) != 0 && line.rfind("bulk_modulus", 0) != 0) kept += line + "\n";
    ASSERT_NE(kept, text) << "the test should drop keys";
    std::ofstream(dir / "config.toml") << kept;
  }
  const auto rows3 = run_protocol(c, dir.string(), RunOptions{false, ""});
  EXPECT_EQ(fs::last_write_time(dir / "state_nu0.8000.json"), t0);
  EXPECT_DOUBLE_EQ(rows3[0]["K"].get<double>(), r["K"].get<double>());
  // a different configuration in the same directory is refused
  RunConfig other = c;
  other.mixture.seed = 2;
  EXPECT_THROW(run_protocol(other, dir.string(), RunOptions{false, ""}), std::runtime_error);
  // the table reads back
  const auto back = read_rows_csv((dir / "states.csv").string());
  ASSERT_EQ(back.size(), 1u);
  EXPECT_NEAR(back[0]["K"].get<double>(), r["K"].get<double>(), 1e-9 * std::abs(r["K"].get<double>()));
  EXPECT_EQ(back[0]["K_method"], "perturbation");
  fs::remove_all(dir);
}
