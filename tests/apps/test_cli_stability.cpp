// Degenerate packings and diverging integrations through the CLI: `modulus` and `certify` on
// particles with coinciding centres, `step` beyond the time-step bound, from a state that gives
// NaN, and with a runaway kinetic energy. Each is a non-zero exit with a message saying why,
// and no output file.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "apps/cli.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/box.hpp"
#include "granmix/snapshot.hpp"
#include "support/packing.hpp"

namespace fs = std::filesystem;
using namespace granmix;
using granmix::testing::CliDir;
using granmix::testing::CliResult;

namespace {

Snapshot lattice() { return granmix::testing::simple_cubic_lattice(); }

/// `count` particles at one point of a box (count = 2: one coincident pair); with `others`,
/// a lattice around them.
std::string coincident(const CliDir& d, const std::string& name, int count, bool others) {
  Snapshot s = others ? lattice() : Snapshot{};
  if (!others) {
    s.box = Box({0.02, 0.02, 0.02});
    s.material = granmix::testing::paper_material();
  }
  const Vec3 p = others ? s.position[5] : Vec3{0.01, 0.01, 0.01};
  for (int k = others ? 1 : 0; k < count; ++k) {
    s.position.push_back(p);
    s.radius.push_back(1.5e-3);
    s.species.push_back(0);
  }
  const std::string f = d.file(name);
  write_snapshot(f, s);
  return f;
}

void expect_refused(const CliResult& r, const std::string& text, const std::string& what) {
  EXPECT_NE(r.status, 0) << what << ": exit 0\nstdout: " << r.out << "\nstderr: " << r.err;
  EXPECT_NE(r.status, -1) << what << ": crashed\n" << r.err;
  EXPECT_NE(r.err.find(text), std::string::npos) << what << ": the message does not say '" << text << "'\n" << r.err;
}

}  // namespace

TEST(CliStability, ModulusAndCertifyRefuseCoincidingCentres) {
  CliDir d;
  for (const std::string& f : {coincident(d, "all_at_one_point.h5", 4, false), coincident(d, "two_coincident.h5", 2, false),
                               coincident(d, "pair_in_lattice.h5", 2, true)}) {
    const std::string name = fs::path(f).filename().string();
    for (const std::string& m : {"linear", "perturbation", "both"})
      expect_refused(d.run("modulus '" + f + "' --method " + m), "coinciding centres", "modulus --method " + m + " " + name);
    expect_refused(d.run("certify '" + f + "' --polish '" + d.file("p.h5") + "'"), "coinciding centres", "certify " + name);
    for (const std::string& m : {"linear", "both"})
      expect_refused(d.run("elastic '" + f + "' --method " + m), "coinciding centres", "elastic --method " + m + " " + name);
    EXPECT_FALSE(fs::exists(d.file("p.h5")));
    const CliResult r = d.run("modulus '" + f + "'");
    EXPECT_EQ(r.out.find("\"K_linear_ok\":true"), std::string::npos) << "an ok K on " << name << ": " << r.out;
  }
  // the same lattice without the extra particle is fine: K > 0, exit 0
  const std::string good = d.file("lattice.h5");
  write_snapshot(good, lattice());
  const CliResult m = d.run("modulus '" + good + "' --method linear");
  EXPECT_EQ(m.status, 0) << m.err;
  EXPECT_NE(m.out.find("\"K_linear_ok\":true"), std::string::npos) << m.out;
  const CliResult e = d.run("elastic '" + good + "'");
  EXPECT_EQ(e.status, 0) << e.err;
  EXPECT_NE(e.out.find("\"ok\":true"), std::string::npos) << e.out;
  const CliResult c = d.run("certify '" + good + "'");
  EXPECT_EQ(c.status, 0) << c.err;
  EXPECT_NE(c.out.find("\"modulus_ok\":true"), std::string::npos) << c.out;
}

TEST(CliStability, StepBoundsTheTimeStepFraction) {
  CliDir d;
  const std::string f = d.file("lattice.h5");
  write_snapshot(f, lattice());
  for (const std::string& v : {"2", "0.21", "0", "-0.01", "nan", "inf"}) {
    const CliResult r = d.run("step '" + f + "' --steps 10 --dt-fraction " + v + " --out '" + d.file("o.h5") + "'");
    expect_refused(r, "--dt-fraction", "step --dt-fraction " + v);
    EXPECT_FALSE(fs::exists(d.file("o.h5"))) << v;
  }
  const CliResult ok = d.run("step '" + f + "' --steps 200 --dt-fraction 0.2 --out '" + d.file("o.h5") + "'");
  EXPECT_EQ(ok.status, 0) << ok.err;
  EXPECT_TRUE(fs::exists(d.file("o.h5")));
}

TEST(CliStability, StepRefusesCoincidingCentresInsteadOfNaN) {
  CliDir d;
  for (const std::string& f : {coincident(d, "two_coincident.h5", 2, false), coincident(d, "pair_in_lattice.h5", 2, true)}) {
    const CliResult r = d.run("step '" + f + "' --steps 100 --out '" + d.file("o.h5") + "'");
    expect_refused(r, "coinciding centres", "step " + f);
    EXPECT_FALSE(fs::exists(d.file("o.h5")));
  }
}

TEST(CliStability, StepStopsADivergingIntegration) {
  // A gas of separated particles with a background viscosity so large that the explicit
  // damping term overshoots (gamma_b dt / m > 2 at dt = t_c/50): the velocities flip sign and
  // grow every step. Nothing overlaps at first; the kinetic energy runs away.
  CliDir d;
  granmix::testing::PackingSpec spec;
  spec.n_a = 20;
  spec.nu = 0.05;
  Snapshot s = granmix::testing::random_gas(spec, 1e-3);
  granmix::testing::random_velocities(s, 0.01, 3);
  s.material = granmix::testing::paper_material(1.0, 1e5);
  const std::string f = d.file("gas.h5");
  write_snapshot(f, s);
  const CliResult r = d.run("step '" + f + "' --steps 3000 --out '" + d.file("o.h5") + "'");
  expect_refused(r, "unstable", "step with a diverging damping term");
  std::printf("  %s", r.err.c_str());
  EXPECT_NE(r.err.find("no --out written"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d.file("o.h5")));
  // a few steps only (fewer than the sampling interval): the check after the last step
  const CliResult q = d.run("step '" + f + "' --steps 200 --out '" + d.file("o.h5") + "'");
  expect_refused(q, "unstable", "step, 200 steps");
  EXPECT_FALSE(fs::exists(d.file("o.h5")));
}
