// The LAMMPS deck of granmix's protocol (src/protocol/run.cpp) with granmix's physics, in the
// settings of the LAMMPS peer setup the project verified (two-particle collisions: t_c and
// e = exp(-gamma t_c / 2 m_ij) for every pair type):
//   pair_style granular, pair_coeff * * hooke k gamma tangential linear_nohistory 0 0
//     damping velocity     the linear spring-dashpot f = k delta + gamma d delta/dt with gamma
//                          a plain force coefficient (kg/s), frictionless; the other damping
//                          modes scale gamma by the reduced mass
//   fix viscous gamma_b    the background drag -gamma_b v on every particle
//   fix deform ... trate   the isotropic true strain rate, a third of the volumetric rate per
//                          axis (granmix's strain_rate_tc convention), remap x
//   neighbor multi         one bin size per type when the radii differ (comm_modify multi)
//   min_style fire         the relaxation of every captured state, at fixed box
// The stages are granmix's: a random gas at nu_init (granmix's own gas of the same seed, so
// both programs start from the same state), mixing, compression to nu_0 at prep_rate_tc,
// relaxation there, loading to nu_max and unloading at strain_rate_tc with a capture at every
// stop, unloading on below nu_0 until p_n falls under the jamming threshold (as run.cpp), then
// for each capture: FIRE to max |F_i| < relax_force_tol <|f_c|>, write_data, the perturbation
// nu -> nu + dnu, FIRE again, K = (2 r_A / k) nu (P_1 - P_0) / dnu (the paper's perturbation
// K, reduced as in bulk_modulus.cpp). The integrators differ: LAMMPS' nve/sphere gives the
// dashpot the half-step velocity, granmix a predicted one (docs/design.md, "Choices").
#include "granmix/lammps_deck.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <sstream>
#include <stdexcept>

#include "granmix/atomic_file.hpp"
#include "granmix/lammps_data.hpp"
#include "granmix/number_text.hpp"
#include "granmix/mixture.hpp"
#include "granmix/pv_curve.hpp"
#include "granmix/version.hpp"
#include "run_dir.hpp"

namespace fs = std::filesystem;

namespace granmix {
namespace {

struct Params {
  double k, gamma, gamma_b, r_a, r_min, dt, tc_aa, vsolid, skin;
  bool multi;
};

/// Units, box, the particles of `data`, the physics and the measurements: the start of the deck
/// and of every state's relaxation after `clear`.
void setup(std::ostream& o, const Params& p, const std::string& data) {
  o << "units si\natom_style sphere\nboundary p p p\n"
    << "read_data " << data << "\n"
    << "neighbor " << exact_text(p.skin) << (p.multi ? " multi" : " bin") << "\n"
    << "neigh_modify delay 0 every 1 check yes\n"
    << (p.multi ? "comm_modify mode multi reduce/multi vel yes\n" : "comm_modify vel yes\n")
    << "pair_style granular\n"
    << "pair_coeff * * hooke " << exact_text(p.k) << " " << exact_text(p.gamma)
    << " tangential linear_nohistory 0.0 0.0 damping velocity\n"
    << "fix nve all nve/sphere\n"
    << "fix bgdamp all viscous " << exact_text(p.gamma_b) << "\n"
    << "timestep " << exact_text(p.dt) << "\n"
    << "compute pvir all pressure NULL virial\n"
    << "compute cz all contact/atom\n"
    << "compute zsum all reduce sum c_cz\n"
    << "compute pl all pair/local force\n"
    << "compute fsum all reduce sum c_pl\n"
    << "variable nu equal " << exact_text(p.vsolid) << "/vol\n"
    << "variable pn equal " << exact_text(2.0 * p.r_a / p.k) << "*c_pvir\n"
    << "variable contacts equal c_zsum/2\n"
    << "variable fmean equal c_fsum/(v_contacts+(v_contacts==0))\n"
    << "thermo_style custom step time v_nu c_pvir v_pn ke v_contacts v_fmean\n"
    << "thermo_modify norm no flush yes\n";
}

/// Deformation to nu_target at the volumetric true strain rate `rate` (1/s), then a change_box
/// onto nu_target exactly (as Driver::deform_to lands on its target).
void deform_to(std::ostream& o, const Params& p, double nu_target, double rate, const std::string& what) {
  o << "# " << what << ": to nu = " << exact_text(nu_target) << "\n"
    << "variable nsteps equal round(abs(ln(" << exact_text(nu_target) << "/v_nu))/" << exact_text(rate * p.dt) << ")\n"
    << "variable trate equal (" << exact_text(rate / 3.0) << ")*(1-2*(v_nu<" << exact_text(nu_target) << "))\n"
    << "fix def all deform 1 x trate ${trate} y trate ${trate} z trate ${trate} remap x\n"
    << "run ${nsteps}\n"
    << "unfix def\n"
    << "variable s equal (v_nu/" << exact_text(nu_target) << ")^(1.0/3.0)\n"
    << "change_box all x scale $(v_s:%.17g) y scale $(v_s:%.17g) z scale $(v_s:%.17g) remap\n";
}

/// FIRE at fixed box to max |F_i| < tol <|f_c|> (min_modify norm max: the largest force on one
/// particle), then the velocities zeroed and the forces of the static state evaluated (run 0).
void fire(std::ostream& o, double tol, long long max_steps) {
  // twice: the second pass measures the tolerance on the relaxed state's mean contact force, as
  // granmix's FIRE confirms its convergence with a fresh mean force (src/integrate/fire.cpp)
  for (int pass = 0; pass < 2; ++pass)
    o << "velocity all set 0.0 0.0 0.0\n"
      << "run 0 post no\n"
      << "variable ftol equal " << exact_text(tol) << "*$(v_fmean:%.17g)\n"
      << "min_style fire\n"
      << "min_modify norm max\n"
      << "minimize 0.0 ${ftol} " << max_steps << " " << max_steps << "\n";
  o << "velocity all set 0.0 0.0 0.0\n"
    << "run 0 post no\n";
}

/// The title-line record of the material of the deck's data files, written by sed after
/// write_data (whose title LAMMPS sets): `granmix import-lammps` reads the material from it.
void write_state(std::ostream& o, const std::string& file, const std::string& title) {
  o << "write_data " << file << ".tmp nocoeff\n"
    << "shell \"\"\"sed -i '1c " << title << "' " << file << ".tmp\"\"\"\n"
    << "shell mv " << file << ".tmp " << file << "\n";
}

}  // namespace

std::string lammps_state_file(double nu) { return "state_" + nu_tag(nu) + ".data"; }
std::string lammps_probe_file(double nu) { return "state_" + nu_tag(nu) + ".txt"; }

LammpsDeck make_lammps_deck(const RunConfig& cfg, const std::string& name) {
  validate_run(cfg);
  const auto& M = cfg.mixture;
  const auto& P = cfg.protocol;
  const Material& mat = cfg.material;
  if (name.empty() || name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_.-") !=
                          std::string::npos)
    throw std::invalid_argument("lammps-deck: name '" + name + "' must be a plain file-name part ([A-Za-z0-9_.-])");
  if (mat.law != "linear")
    throw std::invalid_argument("lammps-deck: material.law = \"" + mat.law +
                                "\": the deck writes the linear spring-dashpot law only (pair granular hooke)");
  if (mat.frictional())
    throw std::invalid_argument("lammps-deck: material.friction = " + exact_text(mat.friction) +
                                ": the deck writes frictionless contacts only (no tangential history)");
  if (P.mass_scaling != 1.0)
    throw std::invalid_argument("lammps-deck: protocol.mass_scaling = " + exact_text(P.mass_scaling) +
                                ": the deck runs the paper's physics only (mass_scaling = 1)");
  if (P.relax_method != "fire")
    throw std::invalid_argument("lammps-deck: protocol.relax_method = \"" + P.relax_method +
                                "\": the deck relaxes with FIRE (min_style fire) only");

  LammpsDeck deck;
  deck.name = name;
  deck.tc_aa = mat.contact_duration(M.r_a, M.r_a);
  const double r_b = M.r_a * M.size_ratio();
  // the shortest contact: the two lightest particles (System::min_contact_duration)
  const double t_min = std::min({mat.contact_duration(M.r_a, M.r_a), mat.contact_duration(M.r_a, r_b),
                                 mat.contact_duration(r_b, r_b)});
  deck.dt = P.dt_fraction * t_min;
  const double speed = P.gas_speed > 0 ? P.gas_speed : 2.0 * M.r_a / (100.0 * deck.tc_aa);
  deck.gas = make_random_gas(M, mat, P.nu_init, speed);
  deck.gas.stage = "gas";
  deck.nus = P.nu_states;
  std::sort(deck.nus.begin(), deck.nus.end(), std::greater<>());

  Params p{};
  p.k = mat.stiffness;
  p.gamma = mat.viscosity;
  p.gamma_b = mat.background_viscosity;
  p.r_a = M.r_a;
  p.r_min = std::min(M.r_a, r_b);
  p.dt = deck.dt;
  p.tc_aa = deck.tc_aa;
  p.vsolid = solid_volume(M);
  p.skin = P.skin * p.r_min;
  p.multi = r_b != M.r_a;
  const double rate = P.strain_rate_tc / deck.tc_aa;
  const double prep_rate = P.prep_rate_tc / deck.tc_aa;
  const auto steps = [&](double t_tc) { return (long long)std::llround(t_tc * deck.tc_aa / deck.dt); };
  const long long pv_every = std::max(1LL, steps(P.pv_every_tc));
  const long long fire_max = std::max(1LL, steps(P.relax_max_tc));
  const std::string record = material_record_text(mat);

  std::ostringstream o;
  o << "# LAMMPS deck written by granmix " << version() << " (granmix lammps-deck): granmix's protocol with\n"
    << "# granmix's physics for N_A = " << M.n_a << ", N_B = " << M.n_b << " (r_B/r_A = " << exact_text(M.size_ratio())
    << "), seed " << M.seed << ".\n"
    << "# Run: mpirun -np 2 lmp -in in." << name << "   (in this directory; reads " << kLammpsGasFile << ")\n"
    << "# Writes " << kLammpsPvFile << " (step time nu P p_n on the unloading), state_<nu>.data (each relaxed\n"
    << "# state; its title records the material for granmix import-lammps), state_<nu>.txt (its\n"
    << "# bulk-modulus probe) and " << kLammpsDoneFile << " at the end.\n"
    << "# t_c(AA) = " << exact_text(deck.tc_aa) << " s, dt = " << exact_text(P.dt_fraction) << " min t_c = " << exact_text(deck.dt)
    << " s, volumetric strain rate " << exact_text(rate) << " 1/s.\n\n";
  setup(o, p, kLammpsGasFile);
  o << "thermo " << pv_every << "\n\n"
    << "# mixing of the gas at nu_init\n"
    << "run " << steps(P.randomize_tc) << "\n";
  deform_to(o, p, P.nu_0, prep_rate, "preparation");
  o << "# relaxation at nu_0\nrun " << steps(P.relax_prep_tc) << "\n";
  deform_to(o, p, P.nu_max, rate, "loading");
  o << "\n# unloading, a capture at every stop; p-V samples every pv_every_tc\n"
    << "fix pv all print " << pv_every << " \"$(step) $(time:%.10g) $(v_nu:%.10g) $(c_pvir:%.10g) $(v_pn:%.10g)\" file "
    << kLammpsPvFile << " screen no title \"# step time nu P p_n\"\n";
  for (double nu : deck.nus) {
    deform_to(o, p, nu, rate, "unloading");
    o << "write_data capture_" << nu_tag(nu) << ".data nocoeff\n";
  }
  deform_to(o, p, P.nu_0, rate, "unloading");
  // below nu_0 in steps of 0.005 while p_n stays above the jamming threshold (run.cpp)
  const int below = std::max(0, int(std::floor((P.nu_0 - 0.5) / 0.005 - 1e-9)));
  if (below > 0) {
  o << "# a small or fine-rich packing can jam below nu_0: unload on while p_n >= " << exact_text(kJammingThreshold) << "\n"
    << "label below\n"
    << "variable j loop " << below << "\n"
    << "if \"${pn} < " << exact_text(kJammingThreshold) << "\" then \"jump SELF unloaded\"\n"
    << "variable target equal " << exact_text(P.nu_0) << "-0.005*${j}\n";
  {
    o << "variable nsteps equal round(abs(ln(v_target/v_nu))/" << exact_text(rate * p.dt) << ")\n"
      << "fix def all deform 1 x trate " << exact_text(rate / 3.0) << " y trate " << exact_text(rate / 3.0) << " z trate "
      << exact_text(rate / 3.0) << " remap x\n"
      << "run ${nsteps}\nunfix def\n";
  }
  // one sampling interval further, so that a sample lies beyond the crossing that stopped
  // the loop (granmix keeps unloading until its samples cross)
  o << "next j\njump SELF below\nlabel unloaded\n"
    << "fix def all deform 1 x trate " << exact_text(rate / 3.0) << " y trate " << exact_text(rate / 3.0) << " z trate "
    << exact_text(rate / 3.0) << " remap x\n"
    << "run " << pv_every << "\nunfix def\n";
  }
  o << "unfix pv\n\n";

  for (double nu : deck.nus) {
    const std::string tag = nu_tag(nu);
    const double dnu = P.dnu;  // dnu_rel nu with dnu_rel = dnu / nu (run.cpp)
    const double sc = std::cbrt(nu / (nu + dnu));
    o << "# ---- state nu = " << tag << ": FIRE, write, perturbation nu -> nu + " << exact_text(dnu) << ", FIRE ----\n"
      << "clear\n";
    setup(o, p, "capture_" + tag + ".data");
    o << "thermo " << fire_max << "\n";
    fire(o, P.relax_force_tol, fire_max);
    o << "variable P0 equal $(c_pvir:%.17g)\n"
      << "variable nu0 equal $(v_nu:%.17g)\n"
      << "variable c0 equal $(v_contacts:%.17g)\n";
    write_state(o, lammps_state_file(nu), "granmix lammps-deck relaxed state nu=" + tag + "; " + record);
    o << "change_box all x scale " << exact_text(sc) << " y scale " << exact_text(sc) << " z scale " << exact_text(sc) << " remap\n";
    fire(o, P.relax_force_tol, fire_max);
    o << "variable P1 equal $(c_pvir:%.17g)\n"
      << "variable K equal " << exact_text(2.0 * M.r_a / mat.stiffness) << "*${nu0}*(${P1}-${P0})/" << exact_text(dnu) << "\n"
      << "print \"# nu P P_perturbed dnu p_n K contacts\" file " << lammps_probe_file(nu) << " screen no\n"
      << "print \"${nu0} ${P0} ${P1} " << exact_text(dnu) << " $(" << exact_text(2.0 * M.r_a / mat.stiffness)
      << "*v_P0:%.17g) $(v_K:%.17g) ${c0}\" append " << lammps_probe_file(nu) << " screen no\n\n";
  }
  o << "print \"finished\" file " << kLammpsDoneFile << " screen no\n";
  deck.text = o.str();
  return deck;
}

void write_lammps_deck(const LammpsDeck& deck, const std::string& dir) {
  fs::create_directories(dir);
  write_lammps_data((fs::path(dir) / kLammpsGasFile).string(), deck.gas);
  write_file_atomically((fs::path(dir) / ("in." + deck.name)).string(), deck.text);
}

}  // namespace granmix
