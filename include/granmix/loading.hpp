// Loading paths of a periodic packing beyond the paper's isotropic one (its outlook: "other
// loading paths ... to follow the full elastic tensor"): uniaxial compression and
// volume-conserving pure shear of the box at a strain rate, with the stress-strain record, and
// an isotropic target pressure reached by feedback on the box volume.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "granmix/analysis.hpp"
#include "granmix/protocol.hpp"
#include "granmix/system.hpp"

namespace granmix {

/// Elastic stress tensor of the current state (Pa, compression positive, as the paper's
/// Eq. stresseq): sigma_ab = (1/V) sum_c f_c d_a d_b / l_c over the touching pairs, f_c the
/// elastic normal force of the contact law, d the branch vector and l = |d|. Updates the
/// neighbour list first.
Tensor3 elastic_stress(System& sys);

enum class LoadingPath {
  isotropic,   ///< compression, rate -r/3 on each axis (volumetric rate r)
  uniaxial,    ///< compression along z at rate r, x and y fixed
  pure_shear,  ///< extension along x at +r and compression along y at -r, z fixed: volume conserved
};

/// "isotropic", "uniaxial", "pure-shear"; throws std::invalid_argument naming the choices.
LoadingPath parse_loading_path(const std::string& name);
const char* loading_path_name(LoadingPath p);

/// The diagonal true strain rate (1/s, dL_k/dt = rate_k L_k) of `path` at magnitude `rate` > 0.
Vec3 loading_rate(LoadingPath path, double rate);

/// One sample of a loading path: the true (logarithmic) strains ln(L_k / L_k0) since its start,
/// the elastic stress tensor (Pa), its pressure tr(sigma)/3, the volume fraction and the
/// kinetic energy (J) of the peculiar motion.
struct StressStrainSample {
  double time = 0.0;  ///< s since the path's start
  Vec3 strain;
  Tensor3 stress{};
  double pressure = 0.0;
  double nu = 0.0;
  double kinetic_energy = 0.0;
};

/// Deforms the system of `d` along `path` at strain-rate magnitude `rate` (1/s) until the
/// loaded axis's strain magnitude reaches `strain` (the last interval shortened to land on it),
/// with a sample at the start and every `sample_every` seconds. Throws std::invalid_argument
/// for rate, strain or sample_every not > 0.
std::vector<StressStrainSample> load_along(Driver& d, LoadingPath path, double rate, double strain,
                                           double sample_every, const std::string& stage);

/// An isotropic target pressure reached by feedback on the box: relax, measure the elastic
/// pressure P, change the volume fraction by a secant step on P(nu) (the first step a probe of
/// size `probe_dnu`), deform there at `rate` and relax again, until |P - target| <= tolerance
/// target. The step is at most `max_dnu` in nu. Quasi-static by construction: every P is that
/// of a relaxed state, so the result is a static packing at the target pressure.
struct PressureControl {
  double target = 0.0;          ///< Pa, > 0
  double tolerance = 1e-3;      ///< relative
  int max_iterations = 30;
  double probe_dnu = 1e-3;
  double max_dnu = 0.01;
  double rate = 0.0;            ///< volumetric strain rate (1/s) of the moves, > 0
};
struct PressureResult {
  bool converged = false;
  int iterations = 0;           ///< relaxations after the first
  double pressure = 0.0;        ///< Pa, of the final relaxed state
  double nu = 0.0;
  std::vector<std::pair<double, double>> history;  ///< (nu, P) of every relaxed state
};
/// `relax` relaxes the system in its fixed box (e.g. FIRE to a force tolerance). Throws
/// std::invalid_argument for a target or rate not > 0.
PressureResult relax_to_pressure(Driver& d, const PressureControl& c, const std::function<void(System&)>& relax,
                                 const std::string& stage);

}  // namespace granmix
