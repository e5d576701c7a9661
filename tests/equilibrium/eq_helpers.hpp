// Test fixtures of the equilibrium suite: lattices with known moduli and small random jammed
// packings made with the engine (random overlapping positions, then FIRE + Newton polish).
#pragma once
// GCC 12 reports -Wmaybe-uninitialized inside its own AVX-512 intrinsics when Eigen's dense
// kernels are inlined with -march=native (a false positive in avx512fintrin.h).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <stdexcept>

#include "granmix/kinsol_certificate.hpp"
#include "granmix/fire.hpp"
#include "granmix/linear_response.hpp"
#include "granmix/snapshot.hpp"
#include "granmix/system.hpp"

namespace granmix::eqtest {

inline constexpr double kR = 1.5e-3;  // r_A, m

inline Material elastic_material(double gamma = 1.0, double gamma_b = 0.1) {
  Material m;  // paper values: rho 2000, k 5e8
  m.viscosity = gamma;
  m.background_viscosity = gamma_b;
  return m;
}

/// Simple cubic lattice, m^3 particles of radius r, nearest-neighbour distance a = 2r - delta.
inline Snapshot sc_lattice(int m, double r, double delta) {
  Snapshot s;
  const double a = 2 * r - delta;
  s.box = Box({m * a, m * a, m * a});
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k) {
        s.position.push_back({(i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a});
        s.radius.push_back(r);
        s.species.push_back(0);
      }
  return s;
}

/// fcc lattice, 4 m^3 particles of radius r, nearest-neighbour distance a = 2r - delta
/// (cubic cell c = a sqrt 2). Sublattice 0 (the cube corners) gets species `corner_species`.
inline Snapshot fcc_lattice(int m, double r, double delta, int corner_species = 0) {
  Snapshot s;
  const double a = 2 * r - delta, c = a * std::numbers::sqrt2;
  s.box = Box({m * c, m * c, m * c});
  const double basis[4][3] = {{0, 0, 0}, {0, 0.5, 0.5}, {0.5, 0, 0.5}, {0.5, 0.5, 0}};
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j)
      for (int k = 0; k < m; ++k)
        for (int b = 0; b < 4; ++b) {
          s.position.push_back({(i + basis[b][0] + 0.25) * c, (j + basis[b][1] + 0.25) * c, (k + basis[b][2] + 0.25) * c});
          s.radius.push_back(r);
          s.species.push_back(b == 0 ? corner_species : 0);
        }
  return s;
}

/// Random (overlapping) positions of n_a spheres r_A and n_b spheres size_ratio r_A at
/// volume fraction nu.
inline Snapshot random_overlapping(int n_a, int n_b, double size_ratio, double nu, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  Snapshot s;
  double vs = 0.0;
  for (int i = 0; i < n_a + n_b; ++i) {
    const bool b = (i % 2 == 1 && i / 2 < n_b) || i >= 2 * n_a;  // interleave species
    const double r = b ? size_ratio * kR : kR;
    s.radius.push_back(r);
    s.species.push_back(b ? 1 : 0);
    vs += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  }
  const double L = std::cbrt(vs / nu);
  s.box = Box({L, L, L});
  for (std::size_t i = 0; i < s.radius.size(); ++i) s.position.push_back({u01(rng) * L, u01(rng) * L, u01(rng) * L});
  s.material = elastic_material();
  return s;
}

/// Random displacements of every particle of `net`, uniform in +-`amplitude` x <delta> per axis.
inline std::vector<Vec3> random_displacements(const ContactNetwork& net, double amplitude, std::uint64_t seed) {
  const double dbar = net.mean_overlap();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<Vec3> u(net.size());
  for (auto& v : u) v = {amplitude * dbar * U(rng), amplitude * dbar * U(rng), amplitude * dbar * U(rng)};
  return u;
}

/// max |H_fd - H| / max |H| at displacements u: H = stiffness_matrix(net, u) against central
/// differences -dF/du of network_forces with step h (m).
inline double stiffness_matrix_fd_error(const ContactNetwork& net, const std::vector<Vec3>& u, double h) {
  const Eigen::MatrixXd H = Eigen::MatrixXd(stiffness_matrix(net, u));
  const std::size_t n = net.size();
  std::vector<Vec3> Fp(n), Fm(n);
  double maxerr = 0.0;
  for (std::size_t p = 0; p < n; ++p)
    for (int c = 0; c < 3; ++c) {
      std::vector<Vec3> up = u, um = u;
      up[p][c] += h;
      um[p][c] -= h;
      network_forces(net, up, Fp);
      network_forces(net, um, Fm);
      for (std::size_t q = 0; q < n; ++q)
        for (int d = 0; d < 3; ++d)
          maxerr = std::max(maxerr, std::abs(-(Fp[q][d] - Fm[q][d]) / (2 * h) - H(3 * q + d, 3 * p + c)));
    }
  return maxerr / H.cwiseAbs().maxCoeff();
}

/// Pressures by contact type of the frozen network strained affinely by exp(+eps) and exp(-eps)
/// (linear strain) and re-balanced by Newton to `ftol`: {P(+eps), P(-eps)}. Throws if Newton
/// fails.
inline std::array<std::array<double, 3>, 2> frozen_strained_pressures(const ContactNetwork& net, double eps,
                                                                      double ftol) {
  std::array<std::array<double, 3>, 2> out{};
  for (int side = 0; side < 2; ++side) {
    const ContactNetwork sn = scaled_network(net, std::exp(side == 0 ? eps : -eps));
    NewtonOptions no;
    no.ftol = ftol;
    const NewtonResult nr = solve_force_balance(sn, no);
    if (!nr.converged) throw std::runtime_error("frozen_strained_pressures: " + nr.flag_name + " " + nr.message);
    out[side] = network_pressure(sn, nr.u);
  }
  return out;
}

/// The paper's perturbation measurement as a central difference: the box of `s` (at volume
/// fraction nu0) compressed and expanded to nu0 +- dnu, each FIRE-relaxed to 1e-10, then
/// nu0 dP/dnu (Pa). Throws if a relaxation does not converge.
inline double perturbation_nu_dP_dnu(const Snapshot& s, double nu0, double dnu) {
  double P[2];
  for (int side = 0; side < 2; ++side) {
    System sys(s);
    const double f = std::cbrt(nu0 / (nu0 + (side == 0 ? dnu : -dnu)));  // linear scale factor of the box
    sys.scale_box({f, f, f});
    FireOptions fo;
    fo.residual_tol = 1e-10;
    if (!fire_relax(sys, fo).converged) throw std::runtime_error("perturbation_nu_dP_dnu: FIRE did not converge");
    P[side] = sys.pressure();
  }
  return nu0 * (P[0] - P[1]) / (2 * dnu);
}

/// A static jammed packing: random overlapping state, FIRE to `fire_tol`, then (optionally)
/// the Newton polish of the certificate.
inline Snapshot jammed_packing(int n_a, int n_b, double size_ratio, double nu, std::uint64_t seed,
                               double fire_tol = 1e-8, bool polish = true) {
  System sys(random_overlapping(n_a, n_b, size_ratio, nu, seed));
  FireOptions fo;
  fo.residual_tol = fire_tol;
  const FireResult fr = fire_relax(sys, fo);
  if (fr.unjammed) throw std::runtime_error("jammed_packing: the packing unjammed (nu below jamming)");
  if (!fr.converged) throw std::runtime_error("jammed_packing: FIRE did not converge");
  Snapshot s = sys.snapshot();
  if (polish) {
    CertificateOptions co;
    co.keep_positions = true;
    co.residual_tol = 1.0;
    const Certificate c = certify_equilibrium(s, co);
    if (!c.converged) throw std::runtime_error("jammed_packing: Newton polish failed: " + c.reason);
    s.position = c.positions;
  }
  return s;
}

}  // namespace granmix::eqtest
