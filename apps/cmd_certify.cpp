// granmix certify SNAPSHOT.h5 [--residual-tol X] [--correction-tol X] [--linear-solver S]
//                 [--polish OUT.h5] [--fire TOL] [--no-modulus] [--strict]
// Equilibrium certificate (KINSOL Newton solve of the non-rattlers' force balance) and the
// linear-response bulk modulus of a snapshot (docs/equilibrium.md). JSON on the last line.
#include <chrono>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "command.hpp"
#include "degenerate.hpp"
#include "granmix/snapshot_hdf5.hpp"
#include "granmix/kinsol_certificate.hpp"
#include "granmix/fire.hpp"
#include "granmix/linear_response.hpp"
#include "granmix/snapshot.hpp"

namespace granmix::cli {
namespace {

/// JSON numbers must be finite: NaN and infinities become null.
nlohmann::json num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

Register reg("certify", "Equilibrium certificate (KINSOL) and linear-response bulk modulus of a snapshot",
             [](CLI::App& app) {
  add_threads_option(app);
  auto snap = std::make_shared<std::string>();
  auto opt = std::make_shared<CertificateOptions>();
  auto polish = std::make_shared<std::string>();
  auto fire_tol = std::make_shared<double>(0.0);
  auto no_modulus = std::make_shared<bool>(false);
  auto strict = std::make_shared<bool>(false);
  auto no_loads = std::make_shared<bool>(false);
  auto lr_solver = std::make_shared<std::string>("auto");
  app.add_option("snapshot", *snap, "HDF5 snapshot")->required();
  app.add_option("--residual-tol", opt->residual_tol, "pass needs max|F_i|/<|f_c|> below this");
  app.add_option("--correction-tol", opt->correction_tol, "pass needs the Newton correction max|u|/<delta> below this");
  app.add_option("--kinetic-tol", opt->kinetic_tol, "pass needs E_kin/E_pot below this; < 0 disables it");
  app.add_option("--ftol", opt->newton.ftol, "Newton solve tolerance on max|F_i|/<|f_c|>");
  app.add_option("--max-step", opt->newton.max_step, "largest Newton step, rms per coordinate in <delta>");
  app.add_option("--linear-solver", opt->newton.linear_solver, "Newton linear solver: auto | klu | pcg")
      ->check(CLI::IsMember({"auto", "klu", "pcg"}));
  add_detector_option(app, "--detector", opt->detector);
  app.add_option("--modulus-solver", *lr_solver, "non-affine solve of the bulk modulus: auto | cg | ldlt")
      ->check(CLI::IsMember({"auto", "cg", "ldlt"}));
  app.add_option("--fire", *fire_tol, "first relax with FIRE to this max|F_i|/<|f_c|> (0 = no)");
  app.add_option("--polish", *polish, "write the Newton-polished state (with the certificate attributes) here");
  app.add_flag("--no-modulus", *no_modulus, "skip the linear-response bulk modulus");
  app.add_flag("--strict", *strict, "exit non-zero when the state does not pass");
  app.add_flag("--no-rattler-loads", *no_loads,
               "leave the forces of the rattlers' contacts out of the non-rattlers' balance (the earlier certificate)");
  return [=] {
    Snapshot s = read_snapshot(*snap);
    require_distinct_centres(s, *snap, "the equilibrium certificate and the bulk modulus");
    nlohmann::json out;
    if (*fire_tol > 0) {
      System sys(s);
      FireOptions fo;
      fo.residual_tol = *fire_tol;
      const FireResult fr = fire_relax(sys, fo);
      out["fire"] = {{"converged", fr.converged}, {"steps", fr.steps}, {"residual", num(fr.residual)}, {"unjammed", fr.unjammed},
                     {"precision_floor", num(fr.precision_floor)},
                     {"seconds", fr.seconds}};
      s = sys.snapshot();
    }
    CertificateOptions co = *opt;
    co.newton.rattler_loads = !*no_loads;
    co.keep_positions = !polish->empty();
    const Certificate c = certify_equilibrium(s, co);
    out.update(certificate_json(c));
    if (!polish->empty()) {
      if (!c.converged) throw std::runtime_error("no polished state: the Newton solve did not converge (" + c.reason + ")");
      Snapshot p = s;
      p.position = c.positions;
      p.velocity.assign(p.size(), Vec3{});
      for (const auto& [key, v] : c.attributes()) p.attributes[key] = v;
      write_snapshot(*polish, p);
      out["polished"] = *polish;
    }
    if (!*no_modulus) {
      LinearResponseOptions lo;
      lo.solver = *lr_solver;
      lo.detector = co.detector;
      // the modulus of the polished state when there is one (the certificate passed or was forced)
      Snapshot m = s;
      if (c.converged && !c.positions.empty()) m.position = c.positions;
      out.update(linear_modulus_json(linear_bulk_modulus(m, lo), s.material, c.passes));
    }
    std::cout << out.dump() << std::endl;
    if (!*no_modulus && !out["modulus_ok"].get<bool>())
      throw std::runtime_error(*snap + ": no bulk modulus: " + out.value("modulus_message", std::string("solve failed")));
    if (*strict && !c.passes) throw std::runtime_error("state does not pass the equilibrium certificate: " + c.reason);
  };
}, 40);

}  // namespace
}  // namespace granmix::cli
