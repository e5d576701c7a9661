// Linear response of a static packing (docs/equilibrium.md): the frozen elastic contact network
// of the non-rattlers, its net forces, its stiffness matrix H (analytic, with the geometric
// pre-stress term) and the bulk modulus from affine strain minus non-affine relaxation,
// split into AA, AB and BB parts (paper section "Bulk modulus", Eq. Bmeasure), and the full
// 6x6 elastic tensor (Born, prestress and non-affine terms; section 4a). Eigen only; the KINSOL
// certificate (granmix/kinsol_certificate.hpp) builds on the same network.
#pragma once
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "granmix/box.hpp"
#include "granmix/contact_law.hpp"
#include "granmix/material.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/vec3.hpp"

namespace granmix {

/// The contacts among the non-rattlers of a state, frozen: each contact is the elastic part of
/// the state's contact law along the branch vector, at overlap r_a + r_b - |d| (the linear law's
/// spring also pulls if the overlap turns negative, so the force balance is smooth within one
/// Newton solve; the Hertz force and its stiffness go to zero there, continuously). Displacements u are
/// measured from the reference positions x0; a bond's branch vector is d = d0 + u_a - u_b,
/// so periodic images never need to be re-evaluated.
struct ContactNetwork {
  struct Bond {
    std::uint32_t a, b;  ///< local particle indices, a < b
    Vec3 d0;             ///< branch vector x_a - x_b (minimum image) in the reference state, m
    double rest;         ///< r_a + r_b, m
    double r_eff;        ///< r_a r_b / (r_a + r_b), m
    int type;            ///< contact type 0 = AA, 1 = AB, 2 = BB
  };
  Box box;                              ///< the (fixed) periodic box
  ContactLaw law{LinearSpringDashpot(Material{})};  ///< elastic part of the state's law (no dashpot)
  /// N/m, the scale of the contact stiffnesses that conditions the solves: the linear law's k,
  /// else the mean tangent stiffness of the bonds in the reference state.
  double stiffness = 0.0;
  std::size_t n_input = 0;              ///< particles in the input state
  std::vector<std::uint32_t> particle;  ///< local index -> input index (non-rattlers only)
  std::vector<std::int32_t> local;      ///< input index -> local index; -1 for rattlers
  std::vector<Vec3> x0;                 ///< reference positions of the non-rattlers, m
  std::vector<Bond> bonds;              ///< contacts between two non-rattlers
  std::size_t input_contacts = 0;       ///< all contacts of the input (rattlers included)
  std::size_t rattler_contacts = 0;     ///< contacts that touch at least one rattler
  double rattler_force_max = 0.0;       ///< N, largest elastic force in those contacts
  /// N, per non-rattler (local index): the summed elastic force k delta n of its contacts with
  /// rattlers in the reference state. The equilibrium certificate adds it to the bond forces as
  /// a fixed external load (granmix/kinsol_certificate.hpp, NewtonOptions::rattler_loads): the relaxed
  /// state was balanced with these contacts, and rattlers do not move in the solve.
  /// network_forces and the linear response do not use it.
  std::vector<Vec3> rattler_load;

  std::size_t size() const { return particle.size(); }
  /// Mean overlap <delta> of the bonds in the reference state (m); 0 without bonds.
  double mean_overlap() const;
  /// Mean elastic contact force <|f_c|> of the bonds in the reference state (N); linear law:
  /// k <delta>.
  double mean_force() const;
  /// Elastic force (N) and its derivative d f / d delta (N/m) of bond b at overlap delta.
  double force(const Bond& b, double delta) const {
    return with_law(law, [&](const auto& l) { return l.elastic_force(delta, b.r_eff); });
  }
  double contact_stiffness(const Bond& b, double delta) const {
    return with_law(law, [&](const auto& l) { return l.stiffness(delta, b.r_eff); });
  }
};

/// Builds the network: all contacts (overlap > 0, minimum image) by `detector`, iterative
/// rattler removal (non_rattler_mask with `min_contacts`), then the bonds among the kept.
ContactNetwork build_contact_network(const Box& box, std::span<const Vec3> position,
                                     std::span<const double> radius, std::span<const std::int32_t> species,
                                     const Material& material, int min_contacts = 4,
                                     const std::string& detector = "hgrid");
ContactNetwork build_contact_network(const Snapshot& s, int min_contacts = 4, const std::string& detector = "hgrid");

/// The same network after a uniform affine scaling x -> s x of the box and of every
/// reference position and branch vector (a volumetric strain eps_v = 3 ln s). rattler_load is
/// copied unchanged.
ContactNetwork scaled_network(const ContactNetwork& net, double s);

/// Net elastic force F_a = sum_bonds (+-) f(rest - |d|) d/|d| on every non-rattler (N) at
/// displacements u (m, one per local particle; empty = all zero). F has size().
void network_forces(const ContactNetwork& net, std::span<const Vec3> u, std::span<Vec3> F);

/// max_a |F_a| / <|f_c|>, with <|f_c|> the reference mean force (0 without bonds).
double network_residual(const ContactNetwork& net, std::span<const Vec3> u);

/// Stiffness matrix H = -dF/du = d^2 E / du du (symmetric, 3 rows per particle, particle a at
/// rows 3a..3a+2). Per bond, with n = d/l, l = |d|, delta = rest - l, f = f(delta) and the
/// law's tangent k_c = d f / d delta (linear: k):
///   K_c = k_c n n^T - (f / l) (I - n n^T),   H_aa += K_c, H_bb += K_c, H_ab = H_ba -= K_c.
/// With pinned >= 0 that particle's three rows and columns are removed (the rigid translation
/// is pinned): particle p > pinned then sits at rows 3(p-1)..3(p-1)+2.
Eigen::SparseMatrix<double> stiffness_matrix(const ContactNetwork& net, std::span<const Vec3> u = {},
                                             int pinned = -1);

/// Pressure tr(sigma)/3 = (1/3V) sum_bonds f l carried by each contact type (Pa), at u.
std::array<double, 3> network_pressure(const ContactNetwork& net, std::span<const Vec3> u = {});

struct LinearResponseOptions {
  /// Non-affine solve of H w = -Xi on the translation-pinned system: "cg" (Eigen conjugate
  /// gradient, Jacobi preconditioner), "ldlt" (Eigen SimplicialLDLT, AMD ordering; the
  /// factorisation of a 3D periodic packing fills in, docs/equilibrium.md) or "auto"
  /// (cg, and ldlt if cg does not converge).
  std::string solver = "auto";
  double cg_tolerance = 1e-12;  ///< relative residual of the CG solve
  int min_contacts = 4;
  std::string detector = "hgrid";
  /// Length scale r_A of K = (2 r_A / k) K' (m; the linear law's reduction, contact_law.hpp);
  /// 0 = radius of species 0 (largest radius if the state has no species 0).
  double r_A = 0.0;
};

struct BulkModulus {
  double K = 0.0;                     ///< (2 r_A / k) nu dP/dnu, with the non-affine relaxation
  std::array<double, 3> K_part{};     ///< AA, AB, BB parts; they sum to K
  double K_affine = 0.0;              ///< (2 r_A / k) x the affine part alone (upper bound)
  double K_energy = 0.0;              ///< K from the energy route (1/9V)[... - Xi^T H^-1 Xi]; = K at equilibrium
  double K_prime = 0.0;               ///< Pa, nu dP/dnu = -dP/d eps_v
  double P = 0.0;                     ///< Pa, pressure of the bonds
  std::array<double, 3> P_part{};     ///< Pa, AA, AB, BB
  double r_A = 0.0;                   ///< m, the scale used
  double volume = 0.0;                ///< m^3, box volume
  std::size_t particles = 0;          ///< non-rattlers
  std::size_t contacts = 0;           ///< bonds
  double xi_norm = 0.0;               ///< |Xi| / (k <l>) per particle (rms; k = ContactNetwork::stiffness): 0 for a Bravais lattice
  double solve_residual = 0.0;        ///< |H w + Xi| / |Xi| of the non-affine solve
  int cg_iterations = 0;              ///< when cg was used
  std::string solver;                 ///< "cg" or "ldlt", as used (empty: no solve was needed)
  bool ok = false;                    ///< the solve succeeded
  std::string message;                ///< why not, when !ok
  double seconds = 0.0;               ///< wall time of assembly + solve
};

/// Linear-response bulk modulus of a static network (positions x0, displacements zero):
///   K' = (1/9V) sum_c [k_c l^2 + 2 f l + (k_c l - f) n . (w_a - w_b)],  H w = -Xi,
///   Xi_a = sum_c (+-) k_c l n  (the mixed derivative d^2E / d eps du_a, eps = ln s),
/// with k_c the law's tangent stiffness of contact c (linear: k).
/// See docs/equilibrium.md for the derivation.
BulkModulus linear_bulk_modulus(const ContactNetwork& net, double r_A, const LinearResponseOptions& opt = {});
/// Builds the network of a snapshot, then as above.
BulkModulus linear_bulk_modulus(const Snapshot& s, const LinearResponseOptions& opt = {});

/// Voigt order of the symmetric index pairs: 1 = xx, 2 = yy, 3 = zz, 4 = yz, 5 = xz, 6 = xy.
inline constexpr int kVoigtPair[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 2}, {0, 2}, {0, 1}};

/// The 6x6 stiffness of a static network by linear response (docs/equilibrium.md section 4a).
/// C_ab (Pa, Voigt, engineering shear strains e_4 = 2 eps_yz, ...) is the increment of the
/// Cauchy stress (tension positive) per unit linear strain (extension positive) about the
/// prestressed reference state, the box deformed by x -> (I + eps) x and the particles
/// re-balanced: equivalently, the increment of the compressive stress sigma = (1/V) sum f l n n
/// per unit compressive strain. With sigma the reference stress (compressive positive):
///   C = C_Born + T - (1/V) Xi^T H^+ Xi,
///   C_Born_ijkl = (1/V) sum_c (k_c l^2 + f l) n_i n_j n_k n_l,
///   T(eps)      = -(eps sigma + sigma eps) + sigma tr(eps)     (the prestress term),
///   Xi_a(eps)   = -dF_a/d eps = sum_c (+-) [(k_c l + f) n (n . eps n) - f eps n].
/// T is not major-symmetric when sigma is not isotropic: C_ab - C_ba = sigma_a [b<=3] - sigma_b [a<=3]
/// (sigma_a the reference stress in Voigt order). Isotropic strain eps = I/3 gives
/// K' = (1/9) sum_{a,b<=3} C_ab, today's linear_bulk_modulus K'.
struct ElasticTensor {
  Eigen::Matrix<double, 6, 6> C = Eigen::Matrix<double, 6, 6>::Zero();         ///< Pa, with the non-affine relaxation
  Eigen::Matrix<double, 6, 6> C_affine = Eigen::Matrix<double, 6, 6>::Zero();  ///< Pa, C_Born + T alone
  /// Pa, the same tensor by the energy route (C_Born + T + (1/V) Xi^T W, H W = -Xi); = C at
  /// force balance (the two routes differ by terms proportional to the net forces).
  Eigen::Matrix<double, 6, 6> C_energy = Eigen::Matrix<double, 6, 6>::Zero();
  std::array<double, 6> stress{};     ///< Pa, reference stress sigma (compressive positive), Voigt order
  double P = 0.0;                     ///< Pa, tr(sigma)/3
  double K = 0.0;                     ///< Pa, (1/9) sum_{a,b<=3} C_ab
  double G = 0.0;                     ///< Pa, Voigt average (C11+C22+C33 - C12-C13-C23 + 3(C44+C55+C66))/15 (C symmetrised)
  /// (C11+C22+C33 - C12-C13-C23)/6, the pure-shear modulus in the principal frame (the
  /// perturbation's G): = G for an isotropic tensor.
  double G_pure_shear = 0.0;
  double G_simple_shear = 0.0;        ///< Pa, (C44+C55+C66)/3: = G for an isotropic tensor
  /// |C_s - C_iso| / |C_s| in the Kelvin (Mandel) norm, C_s the symmetrised C and C_iso its
  /// isotropic part (K, G above); 0 for an isotropic tensor.
  double anisotropy = 0.0;
  /// 2 (C44+C55+C66) / (C11+C22+C33 - C12-C13-C23), Zener's ratio of the cubic average: 1 if isotropic.
  double zener = 0.0;
  double volume = 0.0;                ///< m^3
  std::size_t particles = 0;          ///< non-rattlers
  std::size_t contacts = 0;           ///< bonds
  double solve_residual = 0.0;        ///< largest |H w + Xi| / |Xi| over the six solves
  int cg_iterations = 0;              ///< summed over the six solves, when cg was used
  std::string solver;                 ///< "cg" or "ldlt", as used (empty: no solve was needed)
  bool ok = false;
  std::string message;
  double seconds = 0.0;               ///< wall time of assembly + solves
};

/// The tensor of a static network (positions x0, displacements zero): six right-hand sides on
/// one setup of the solver of LinearResponseOptions (cg: one preconditioner; ldlt: one
/// factorisation), the law's tangent k_c and force f for each bond (any law, with_law).
ElasticTensor linear_elastic_tensor(const ContactNetwork& net, const LinearResponseOptions& opt = {});
/// Builds the network of a snapshot (rattlers removed), then as above.
ElasticTensor linear_elastic_tensor(const Snapshot& s, const LinearResponseOptions& opt = {});

/// K, G, G_pure_shear, G_simple_shear, anisotropy and zener of a Voigt tensor C (Pa), as
/// ElasticTensor defines them.
struct IsotropicMeasures {
  double K = 0, G = 0, G_pure_shear = 0, G_simple_shear = 0, anisotropy = 0, zener = 0;
};
IsotropicMeasures isotropic_measures(const Eigen::Matrix<double, 6, 6>& C);

/// The tensor as `granmix elastic` reports it: C (6 rows of 6, Pa), C_affine, stress, P, K, G,
/// G_pure_shear, G_simple_shear, anisotropy, zener, their reductions K_reduced, G_reduced by the
/// material's law with r_A (as states.csv's K), p_n, and the solve's fields; non-finite as null.
nlohmann::json elastic_tensor_json(const ElasticTensor& E, const Material& material, double r_A);

/// The linear-response K as `granmix certify` reports it (and the Python module's certify): K,
/// its parts, K_affine, K_prime, P and p_n (reduced by the material's law), modulus_ok (never
/// true without a finite K), modulus_of_static_state, the solver, the time, and
/// modulus_message when not ok; non-finite numbers as null (docs/format.md).
nlohmann::json linear_modulus_json(BulkModulus K, const Material& material, bool of_static_state);

/// r_A of a state: radius of the first species-0 particle, else the largest radius.
double reference_radius_A(std::span<const double> radius, std::span<const std::int32_t> species);

}  // namespace granmix
