// The LAMMPS deck of `granmix lammps-deck`: the commands and values that carry the physics
// (stiffness, damping, background drag, time step, strain rate, the stops, the perturbation),
// the refusals, and (where LAMMPS is installed) a tiny system run end to end with `lmp`, its
// relaxed state imported back and its bulk-modulus probe checked against granmix's own.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "granmix/config.hpp"
#include "granmix/lammps_data.hpp"
#include "granmix/lammps_deck.hpp"
#include "granmix/mixture.hpp"
#include "granmix/run.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "support/optional_skip.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using namespace granmix;

namespace {

std::string g17(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

/// The linear law's contact duration from its formula (paper section 2), independent of
/// Material::contact_duration: t_c = pi / sqrt(k / m_ij - (gamma / 2 m_ij)^2).
double tc_formula(double k, double gamma, double rho, double ri, double rj) {
  const double mi = rho * 4.0 / 3.0 * std::numbers::pi * ri * ri * ri;
  const double mj = rho * 4.0 / 3.0 * std::numbers::pi * rj * rj * rj;
  const double m = mi * mj / (mi + mj);
  return std::numbers::pi / std::sqrt(k / m - std::pow(gamma / (2 * m), 2));
}

/// The number that follows `prefix` at its first occurrence in `text` (NaN when absent): for
/// values whose last digit depends on the order of the operations that made them.
double number_after(const std::string& text, const std::string& prefix) {
  const auto p = text.find(prefix);
  if (p == std::string::npos) return NAN;
  return std::strtod(text.c_str() + p + prefix.size(), nullptr);
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

/// The paper's mixture at N_B = 400 (r_B/r_A = 0.5) with a stiffer, more damped material than
/// the defaults, so that no value of the deck can come from a hard-coded default.
RunConfig bidisperse() {
  RunConfig c;
  c.mixture.n_a = 1000;
  c.mixture.n_b = 400;
  c.material.stiffness = 7.5e8;
  c.material.viscosity = 1.25;
  c.material.background_viscosity = 0.15;
  c.protocol.nu_states = {0.72, 0.80, 0.69};
  c.protocol.strain_rate_tc = 2e-4;
  return c;
}

}  // namespace

TEST(LammpsDeck, ThePhysicsCommandsCarryTheConfiguredValues) {
  const RunConfig c = bidisperse();
  const LammpsDeck d = make_lammps_deck(c, "mix");
  const std::string& t = d.text;
  // the linear spring-dashpot law with gamma a plain force coefficient, frictionless
  EXPECT_NE(t.find("pair_style granular\n"), std::string::npos);
  EXPECT_NE(t.find("pair_coeff * * hooke 750000000 1.25 tangential linear_nohistory 0.0 0.0 damping velocity\n"),
            std::string::npos)
      << t.substr(0, 2000);
  EXPECT_NE(t.find("fix bgdamp all viscous " + g17(0.15) + "\n"), std::string::npos);
  EXPECT_NE(t.find("fix nve all nve/sphere\n"), std::string::npos);
  // dt = dt_fraction * t_c(BB): the two lightest particles, r_B = r_A (phi n_a / n_b)^(1/3)
  const double r_a = 1.5e-3, r_b = r_a * std::cbrt(0.05 * 1000 / 400.0);
  const double tc_aa = tc_formula(7.5e8, 1.25, 2000, r_a, r_a);
  const double dt = tc_formula(7.5e8, 1.25, 2000, r_b, r_b) / 50;
  EXPECT_NEAR(d.dt, dt, 1e-12 * dt);
  EXPECT_NEAR(d.tc_aa, tc_aa, 1e-12 * tc_aa);
  EXPECT_NE(t.find("timestep " + g17(d.dt) + "\n"), std::string::npos);
  // size ratio 0.5: neighbor multi (one bin size per type), skin 0.4 r_min, comm multi
  EXPECT_NEAR(number_after(t, "\nneighbor "), 0.4 * r_b, 1e-15 * r_b);
  EXPECT_NE(t.find(" multi\nneigh_modify delay 0 every 1 check yes\n"), std::string::npos);
  EXPECT_NE(t.find("comm_modify mode multi reduce/multi vel yes\n"), std::string::npos);
  // loading and unloading at eps_v = 2e-4 / t_c(AA), a third per axis; the preparation at 1e-3
  // (the strings from the deck's own t_c(AA), equal to the formula's to 1e-12 above)
  const double rate = 2e-4 / d.tc_aa;
  EXPECT_NE(t.find("variable trate equal (" + g17(rate / 3) + ")*(1-2*(v_nu<" + g17(0.82) + "))"), std::string::npos);
  EXPECT_NE(t.find("variable trate equal (" + g17(1e-3 / d.tc_aa / 3) + ")*(1-2*(v_nu<" + g17(0.64) + "))"),
            std::string::npos);
  EXPECT_NE(t.find("/" + g17(rate * d.dt) + ")"), std::string::npos) << "steps of a deformation: ln(nu_t/nu) / (rate dt)";
  EXPECT_EQ(count(t, "fix def all deform 1 x trate ${trate} y trate ${trate} z trate ${trate} remap x"), 2u + 3u + 1u)
      << "preparation, loading, three stops and nu_0";
  // mixing 200 t_c(AA) and relaxation 1000 t_c(AA) at nu_0
  EXPECT_NE(t.find("run " + std::to_string(std::llround(200 * d.tc_aa / d.dt)) + "\n"), std::string::npos);
  EXPECT_NE(t.find("run " + std::to_string(std::llround(1000 * d.tc_aa / d.dt)) + "\n"), std::string::npos);
  // the stops in descending order, each captured, then relaxed by FIRE and written
  ASSERT_EQ(d.nus, (std::vector<double>{0.80, 0.72, 0.69}));
  const auto c80 = t.find("write_data capture_0.8000.data"), c72 = t.find("write_data capture_0.7200.data"),
             c69 = t.find("write_data capture_0.6900.data");
  ASSERT_NE(c80, std::string::npos);
  ASSERT_NE(c72, std::string::npos);
  ASSERT_NE(c69, std::string::npos);
  EXPECT_LT(c80, c72);
  EXPECT_LT(c72, c69);
  for (const char* tag : {"0.8000", "0.7200", "0.6900"}) {
    EXPECT_NE(t.find(std::string("read_data capture_") + tag + ".data"), std::string::npos) << tag;
    EXPECT_NE(t.find(std::string("shell mv state_") + tag + ".data.tmp state_" + tag + ".data"), std::string::npos) << tag;
    EXPECT_NE(t.find(std::string("file state_") + tag + ".txt"), std::string::npos) << tag;
  }
  EXPECT_EQ(count(t, "min_style fire\n"), 3u * 4u) << "two FIRE passes for each state and for its perturbation";
  EXPECT_EQ(count(t, "min_modify norm max\n"), 3u * 4u);
  // FIRE to max |F_i| < 1e-6 <|f_c|>, at most relax_max_tc = 6000 t_c(AA)
  const long long fire_max = std::llround(6000 * d.tc_aa / d.dt);
  EXPECT_NE(t.find("minimize 0.0 ${ftol} " + std::to_string(fire_max) + " " + std::to_string(fire_max)),
            std::string::npos);
  EXPECT_NE(t.find("variable ftol equal " + g17(1e-6) + "*$(v_fmean:%.17g)"), std::string::npos);
  // the perturbation nu -> nu + dnu (dnu = 1.5e-4) and K = (2 r_A / k) nu dP / dnu
  // (the first change_box after each state's write_data)
  for (const auto& [tag, nu] : {std::pair<std::string, double>{"0.8000", 0.80}, {"0.6900", 0.69}}) {
    const std::string after = t.substr(t.find("shell mv state_" + tag + ".data.tmp"));
    EXPECT_NEAR(number_after(after, "change_box all x scale "), std::cbrt(nu / (nu + 1.5e-4)), 1e-15) << tag;
  }
  EXPECT_NE(t.find("variable K equal " + g17(2 * r_a / 7.5e8) + "*${nu0}*(${P1}-${P0})/" + g17(1.5e-4)),
            std::string::npos);
  // p_n = 2 r_A P / k, and nu from the solid volume of the mixture
  EXPECT_NE(t.find("variable pn equal " + g17(2 * r_a / 7.5e8) + "*c_pvir\n"), std::string::npos);
  EXPECT_NE(t.find("variable nu equal " + g17(solid_volume(c.mixture)) + "/vol\n"), std::string::npos);
  // the title of every relaxed state records the material
  EXPECT_NE(t.find("granmix material: law=linear stiffness=7.5e+08 viscosity=1.25 background_viscosity=0.15"),
            std::string::npos);
  EXPECT_NE(t.find("print \"finished\" file done.txt"), std::string::npos);
  // the unloading goes on below nu_0 while p_n >= 1e-5 (28 steps of 0.005 down to 0.5)
  EXPECT_NE(t.find("if \"${pn} < " + g17(1e-5) + "\" then \"jump SELF unloaded\""), std::string::npos);
  EXPECT_NE(t.find("variable j loop 27\n"), std::string::npos);
}

TEST(LammpsDeck, MonodisperseUsesBinsAndTheGasIsGranmixsOwn) {
  RunConfig c;  // N_B = 50: r_B = r_A
  const LammpsDeck d = make_lammps_deck(c, "mono");
  EXPECT_NE(d.text.find("neighbor " + g17(0.4 * 1.5e-3) + " bin\n"), std::string::npos);
  EXPECT_NE(d.text.find("comm_modify vel yes\n"), std::string::npos);
  EXPECT_EQ(d.text.find("multi"), std::string::npos);
  EXPECT_NEAR(d.dt, tc_formula(5e8, 1.0, 2000, 1.5e-3, 1.5e-3) / 50, 1e-20);
  const double tc = tc_formula(5e8, 1.0, 2000, 1.5e-3, 1.5e-3);
  const Snapshot gas = make_random_gas(c.mixture, c.material, 0.3, 2 * 1.5e-3 / (100 * tc));
  ASSERT_EQ(d.gas.size(), 1050u);
  for (std::size_t i = 0; i < gas.size(); i += 101) {
    EXPECT_EQ(d.gas.position[i].x, gas.position[i].x);
    EXPECT_EQ(d.gas.velocity[i].z, gas.velocity[i].z);
  }
  // another seed is another gas
  RunConfig c2 = c;
  c2.mixture.seed = 2;
  EXPECT_NE(make_lammps_deck(c2, "mono").gas.position[0].x, gas.position[0].x);
}

TEST(LammpsDeck, WritesTheDeckAndTheGasWithItsMaterial) {
  granmix::testing::TestDir dir;
  const LammpsDeck d = make_lammps_deck(bidisperse(), "mix");
  write_lammps_deck(d, dir.file("deck"));
  std::ifstream in(dir.file("deck/in.mix"));
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), d.text);
  const LammpsData g = read_lammps_data_file(dir.file("deck/gas.data"));
  EXPECT_EQ(g.snapshot.size(), 1400u);
  ASSERT_TRUE(g.recorded.law.has_value());
  EXPECT_EQ(*g.recorded.law, "linear");
  EXPECT_EQ(g.recorded.values.at("stiffness"), 7.5e8);
  EXPECT_EQ(g.recorded.values.at("viscosity"), 1.25);
  EXPECT_EQ(g.recorded.values.at("background_viscosity"), 0.15);
  EXPECT_EQ(g.snapshot.velocity.size(), 1400u);
}

TEST(LammpsDeck, RefusesWhatPairGranularHookeCannotRun) {
  auto message = [](const RunConfig& c, const std::string& name = "x") {
    try {
      (void)make_lammps_deck(c, name);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  RunConfig h;
  h.material.law = "hertz";
  EXPECT_NE(message(h).find("material.law"), std::string::npos);
  RunConfig m;
  m.protocol.mass_scaling = 10;
  EXPECT_NE(message(m).find("mass_scaling"), std::string::npos);
  RunConfig r;
  r.protocol.relax_method = "damped";
  EXPECT_NE(message(r).find("relax_method"), std::string::npos);
  EXPECT_NE(message(RunConfig{}, "a/b").find("name"), std::string::npos);
  EXPECT_NE(message(RunConfig{}, "").find("name"), std::string::npos);
  RunConfig bad;
  bad.mixture.n_b = 10;  // r_B > r_A
  EXPECT_NE(message(bad), "");
}

namespace {
bool have_lmp() { return std::system("command -v lmp > /dev/null 2>&1") == 0; }

/// The tiny monodisperse case: 105 spheres, a faster protocol, two stops.
RunConfig tiny() {
  RunConfig c;
  c.mixture.n_a = 100;
  c.mixture.n_b = 5;
  c.protocol.nu_states = {0.72, 0.80};
  c.protocol.nu_max = 0.80;
  c.protocol.strain_rate_tc = 1e-3;
  c.protocol.randomize_tc = 20;
  c.protocol.relax_prep_tc = 50;
  return c;
}
}  // namespace

TEST(LammpsDeck, TinySystemRunsOnLammpsAndItsStatesImport) {
  if (!have_lmp()) {  // braces: the macro is two statements
    GRANMIX_OPTIONAL_SKIP("LAMMPS (lmp) is not installed: scripts/setup installs it with GRANMIX_WITH_LAMMPS=1");
  }
  granmix::testing::TestDir dir;
  const RunConfig cfg = tiny();
  const LammpsDeck d = make_lammps_deck(cfg, "tiny");
  const std::string work = dir.file("deck");
  write_lammps_deck(d, work);
  const std::string cmd = "cd '" + work + "' && OMP_NUM_THREADS=1 lmp -nocite -in in.tiny -log log.lammps -screen none";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "see " << work << "/log.lammps";
  ASSERT_TRUE(fs::exists(work + "/done.txt"));
  // the relaxed state at 0.80 through the CLI, its material from the title record alone
  const std::string h5 = dir.file("s.h5");
  ASSERT_EQ(std::system((std::string(GRANMIX_EXE) + " import-lammps '" + work + "/state_0.8000.data' --out '" + h5 +
                         "' > /dev/null").c_str()),
            0);
  const Snapshot s = read_snapshot(h5);
  ASSERT_EQ(s.size(), 105u);
  EXPECT_EQ(s.material.law, "linear");
  EXPECT_EQ(s.material.stiffness, 5e8);
  EXPECT_EQ(s.material.viscosity, 1.0);
  EXPECT_EQ(s.material.background_viscosity, 0.1);
  double vs = 0;
  for (double r : s.radius) vs += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(vs / s.box.volume(), 0.80, 1e-9) << "the stop lands on nu exactly";
  // the deck's probe: K by the perturbation, as granmix measures it on the same state
  std::ifstream probe(work + "/state_0.8000.txt");
  std::string header;
  std::getline(probe, header);
  double nu, p0, p1, dnu, pn, k, contacts;
  ASSERT_TRUE(probe >> nu >> p0 >> p1 >> dnu >> pn >> k >> contacts);
  EXPECT_NEAR(nu, 0.80, 1e-9);
  EXPECT_EQ(dnu, 1.5e-4);
  EXPECT_GT(k, 0.3);
  EXPECT_NEAR(pn, 2 * 1.5e-3 * p0 / 5e8, 1e-12 * pn);
  const auto cols = bulk_modulus_columns(cfg, s);
  EXPECT_NEAR(k, cols["K_perturbation"].get<double>(), 0.01 * k)
      << "the deck's K against granmix's perturbation of the imported state";
  // a static state: granmix's FIRE finds it balanced to the deck's tolerance
  EXPECT_GT(contacts, 3 * 105 / 2.0);
  // p-V samples of the unloading, down past the jamming threshold
  std::ifstream pv(work + "/pv_unload.txt");
  std::string line;
  double last_pn = 1, first_nu = 0, last_nu = 1;
  int n = 0;
  while (std::getline(pv, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double step, time, nu_s, P, pn_s;
    ASSERT_TRUE(ls >> step >> time >> nu_s >> P >> pn_s) << line;
    if (n++ == 0) first_nu = nu_s;
    last_nu = nu_s;
    last_pn = pn_s;
  }
  EXPECT_GT(n, 10);
  EXPECT_NEAR(first_nu, 0.80, 0.011) << "a sample every 500 steps, d ln nu = 2e-5 per step";
  EXPECT_LT(last_pn, 1e-5) << "the unloading ends below the jamming threshold";
  EXPECT_LT(last_nu, 0.70);
}
