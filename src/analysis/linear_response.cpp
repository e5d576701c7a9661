// Frozen contact network, its stiffness matrix and the linear-response bulk modulus
// (derivation in docs/equilibrium.md).
// GCC 12 reports -Wmaybe-uninitialized inside its own AVX-512 intrinsics when Eigen's sparse
// kernels are inlined here with -march=native (a false positive in avx512fintrin.h).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#include "granmix/linear_response.hpp"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "granmix/detector.hpp"
#include "granmix/particles.hpp"
#include "granmix/rattlers.hpp"
#include "granmix/number_text.hpp"

namespace granmix {

namespace {
Vec3 branch(const ContactNetwork::Bond& b, std::span<const Vec3> u) {
  return u.empty() ? b.d0 : b.d0 + u[b.a] - u[b.b];
}

void check_u(const ContactNetwork& net, std::span<const Vec3> u) {
  if (!u.empty() && u.size() != net.size())
    throw std::invalid_argument("contact network: displacement vector has the wrong size");
}

/// The outcome of the non-affine solve H W = R (H in units of the contact stiffness).
struct NonAffineSolve {
  bool ok = false;
  std::string solver, message;
  int cg_iterations = 0;  ///< summed over the columns of R
  double residual = 0.0;  ///< largest |H w - r| / |r| over the columns
};

/// Solves H W = R by opt.solver (cg, ldlt, or auto: cg, then ldlt if cg does not converge),
/// one preconditioner or factorisation for every column of R (a vector or a matrix).
template <class Rhs>
NonAffineSolve solve_non_affine(const Eigen::SparseMatrix<double>& H, const Rhs& rhs, Rhs& w,
                                const LinearResponseOptions& opt, const char* who) {
  NonAffineSolve out;
  if (opt.solver != "auto" && opt.solver != "cg" && opt.solver != "ldlt")
    throw std::invalid_argument(std::string(who) + ": unknown solver '" + opt.solver + "' (expected auto, cg or ldlt)");
  const std::ptrdiff_t dim = H.rows();
  bool solved = false;
  if (opt.solver == "cg" || opt.solver == "auto") {
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
    cg.setTolerance(opt.cg_tolerance);
    cg.setMaxIterations(int(std::max<std::ptrdiff_t>(1000, std::min<std::ptrdiff_t>(20 * dim, 200000))));
    cg.compute(H);
    solved = true;
    for (Eigen::Index c = 0; c < rhs.cols(); ++c) {  // per column, so each one's convergence is seen
      if (rhs.col(c).norm() == 0.0) {
        w.col(c).setZero();
        continue;
      }
      w.col(c) = cg.solve(rhs.col(c));
      out.cg_iterations += int(cg.iterations());
      solved = solved && cg.info() == Eigen::Success;
    }
    out.solver = "cg";
    if (!solved) out.message = "conjugate gradient did not converge";
  }
  if (!solved && (opt.solver == "ldlt" || opt.solver == "auto")) {
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
    out.solver = "ldlt";
    if (ldlt.info() != Eigen::Success) {
      out.message = "SimplicialLDLT factorisation failed (singular stiffness matrix: floppy modes?)";
    } else {
      w = ldlt.solve(rhs);
      solved = true;
      out.message.clear();
    }
  }
  out.ok = solved;
  for (Eigen::Index c = 0; c < rhs.cols(); ++c) {
    const double rn = rhs.col(c).norm();
    if (rn > 0) out.residual = std::max(out.residual, (H * w.col(c) - rhs.col(c)).norm() / rn);
  }
  if (out.ok && !(out.residual < 1e-6)) {
    out.ok = false;
    out.message = "non-affine solve inaccurate (relative residual " + gtext(out.residual) + ")";
  }
  return out;
}
}  // namespace

double ContactNetwork::mean_force() const {
  if (bonds.empty()) return 0.0;
  // the linear law: k <delta> (as before the law became an interface: the same rounding)
  if (const auto* lin = std::get_if<LinearSpringDashpot>(&law)) return lin->elastic_force(mean_overlap());
  double s = 0.0;
  for (const auto& b : bonds) s += force(b, b.rest - norm(b.d0));
  return s / double(bonds.size());
}

double ContactNetwork::mean_overlap() const {
  if (bonds.empty()) return 0.0;
  double s = 0.0;
  for (const auto& b : bonds) s += b.rest - norm(b.d0);
  return s / double(bonds.size());
}

double reference_radius_A(std::span<const double> radius, std::span<const std::int32_t> species) {
  double rmax = 0.0;
  for (std::size_t i = 0; i < radius.size(); ++i) {
    if (species[i] == 0) return radius[i];
    rmax = std::max(rmax, radius[i]);
  }
  return rmax;
}

ContactNetwork build_contact_network(const Box& box, std::span<const Vec3> x, std::span<const double> r,
                                     std::span<const std::int32_t> sp, const Material& material,
                                     int min_contacts, const std::string& detector) {
  const std::size_t n = x.size();
  if (r.size() != n || sp.size() != n) throw std::invalid_argument("contact network: array sizes differ");
  ContactNetwork net;
  net.box = Box(box.lengths());
  net.law = elastic_only(make_contact_law(material));
  net.n_input = n;
  std::vector<Vec3> xw(n);
  for (std::size_t i = 0; i < n; ++i) xw[i] = box.wrap(x[i]);
  auto det = make_detector(detector);
  const std::vector<Contact> contacts = find_contacts(*det, net.box, xw, r);
  net.input_contacts = contacts.size();
  const auto keep = non_rattler_mask(n, contacts, min_contacts);
  net.local.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i]) {
      net.local[i] = std::int32_t(net.particle.size());
      net.particle.push_back(std::uint32_t(i));
      net.x0.push_back(xw[i]);
    }
  net.rattler_load.assign(net.particle.size(), Vec3{});
  for (const Contact& c : contacts) {
    if (keep[c.i] && keep[c.j]) {
      ContactNetwork::Bond b;
      b.a = std::uint32_t(net.local[c.i]);
      b.b = std::uint32_t(net.local[c.j]);
      b.d0 = net.box.minimum_image(xw[c.i] - xw[c.j]);
      b.rest = r[c.i] + r[c.j];
      b.r_eff = effective_radius(r[c.i], r[c.j]);
      b.type = contact_type(sp[c.i], sp[c.j]);
      net.bonds.push_back(b);
    } else {
      ++net.rattler_contacts;
      ContactNetwork::Bond rb;
      rb.r_eff = effective_radius(r[c.i], r[c.j]);
      const double fc = net.force(rb, c.overlap);
      net.rattler_force_max = std::max(net.rattler_force_max, fc);
      // the force of a rattler on a non-rattler neighbour: the elastic force along the branch
      // vector from the rattler to it (repulsive)
      if (keep[c.i] || keep[c.j]) {
        const Vec3 d = net.box.minimum_image(xw[c.i] - xw[c.j]);  // from j to i
        const double l = norm(d);
        if (l > 0) {
          const Vec3 f = (fc / l) * d;  // force on i
          if (keep[c.i]) net.rattler_load[std::size_t(net.local[c.i])] += f;
          else net.rattler_load[std::size_t(net.local[c.j])] -= f;
        }
      }
    }
  }
  if (const auto* lin = std::get_if<LinearSpringDashpot>(&net.law)) {
    net.stiffness = lin->k;
  } else {
    double sk = 0.0;
    for (const auto& b : net.bonds) sk += net.contact_stiffness(b, b.rest - norm(b.d0));
    net.stiffness = net.bonds.empty() ? 1.0 : sk / double(net.bonds.size());
  }
  return net;
}

ContactNetwork build_contact_network(const Snapshot& s, int min_contacts, const std::string& detector) {
  if (s.material.frictional())
    throw std::invalid_argument("a frictional packing (material.friction = " + gtext(s.material.friction) +
                                "): the contact network of linear response and of the equilibrium certificate "
                                "models frictionless contacts only");
  return build_contact_network(s.box, s.position, s.radius, s.species, s.material, min_contacts, detector);
}

ContactNetwork scaled_network(const ContactNetwork& net, double s) {
  if (!(s > 0)) throw std::invalid_argument("scaled_network: scale factor must be > 0");
  ContactNetwork out = net;
  out.box = Box(s * net.box.lengths());
  for (auto& p : out.x0) p = s * p;
  for (auto& b : out.bonds) b.d0 = s * b.d0;
  return out;
}

void network_forces(const ContactNetwork& net, std::span<const Vec3> u, std::span<Vec3> F) {
  check_u(net, u);
  if (F.size() != net.size()) throw std::invalid_argument("network_forces: force vector has the wrong size");
  std::fill(F.begin(), F.end(), Vec3{});
  for (const auto& b : net.bonds) {
    const Vec3 d = branch(b, u);
    const double l = norm(d);
    // f n with n = d / l: force on a (pushes a away from b when the overlap is positive)
    const Vec3 f = (net.force(b, b.rest - l) / l) * d;
    F[b.a] += f;
    F[b.b] -= f;
  }
}

double network_residual(const ContactNetwork& net, std::span<const Vec3> u) {
  const double fm = net.mean_force();
  if (!(fm > 0)) return 0.0;
  std::vector<Vec3> F(net.size());
  network_forces(net, u, F);
  double m = 0.0;
  for (const auto& f : F) m = std::max(m, norm(f));
  return m / fm;
}

Eigen::SparseMatrix<double> stiffness_matrix(const ContactNetwork& net, std::span<const Vec3> u, int pinned) {
  check_u(net, u);
  const std::ptrdiff_t n = std::ptrdiff_t(net.size());
  if (pinned >= n) throw std::invalid_argument("stiffness_matrix: pinned particle out of range");
  const std::ptrdiff_t dim = 3 * (pinned >= 0 ? n - 1 : n);
  auto row = [pinned](std::uint32_t p) -> std::ptrdiff_t {
    if (pinned < 0 || std::int64_t(p) < pinned) return 3 * std::ptrdiff_t(p);
    if (std::int64_t(p) == pinned) return -1;
    return 3 * (std::ptrdiff_t(p) - 1);
  };
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(net.bonds.size() * 36);
  for (const auto& b : net.bonds) {
    const Vec3 d = branch(b, u);
    const double l = norm(d);
    const Vec3 nv = d / l;
    const double f = net.force(b, b.rest - l);
    const double k = net.contact_stiffness(b, b.rest - l);
    const double g = f / l;  // geometric (pre-stress) term
    double Kc[3][3];
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) Kc[p][q] = (k + g) * nv[p] * nv[q] - (p == q ? g : 0.0);
    const std::ptrdiff_t ra = row(b.a), rb = row(b.b);
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) {
        const double v = Kc[p][q];
        if (ra >= 0) t.emplace_back(int(ra + p), int(ra + q), v);
        if (rb >= 0) t.emplace_back(int(rb + p), int(rb + q), v);
        if (ra >= 0 && rb >= 0) {
          t.emplace_back(int(ra + p), int(rb + q), -v);
          t.emplace_back(int(rb + p), int(ra + q), -v);
        }
      }
  }
  Eigen::SparseMatrix<double> H(dim, dim);
  H.setFromTriplets(t.begin(), t.end());
  H.makeCompressed();
  return H;
}

std::array<double, 3> network_pressure(const ContactNetwork& net, std::span<const Vec3> u) {
  check_u(net, u);
  std::array<double, 3> P{0, 0, 0};
  for (const auto& b : net.bonds) {
    const double l = norm(branch(b, u));
    P[b.type] += net.force(b, b.rest - l) * l;
  }
  const double V = net.box.volume();
  for (auto& p : P) p /= 3.0 * V;
  return P;
}

BulkModulus linear_bulk_modulus(const ContactNetwork& net, double r_A, const LinearResponseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  BulkModulus res;
  res.r_A = r_A;
  res.volume = net.box.volume();
  res.particles = net.size();
  res.contacts = net.bonds.size();
  res.P_part = network_pressure(net);
  res.P = res.P_part[0] + res.P_part[1] + res.P_part[2];
  if (!(r_A > 0)) throw std::invalid_argument("linear_bulk_modulus: r_A must be > 0");
  const double k = net.stiffness;
  const double V = res.volume;
  const std::size_t n = net.size();
  if (net.bonds.empty() || n < 2) {
    res.ok = true;
    res.message = "no contact network (all particles are rattlers)";
    return res;
  }
  // Affine force vector Xi_a = d^2E / (d eps du_a) = sum_c (+-) k l n (pinned particle 0 dropped).
  const int pinned = 0;
  const std::ptrdiff_t dim = 3 * std::ptrdiff_t(n - 1);
  Eigen::VectorXd xi = Eigen::VectorXd::Zero(dim);
  double affine = 0.0, mean_l = 0.0;
  for (const auto& b : net.bonds) {
    const double l = norm(b.d0);
    const Vec3 nv = b.d0 / l;
    const double f = net.force(b, b.rest - l);
    const double kc = net.contact_stiffness(b, b.rest - l);
    affine += kc * l * l + 2.0 * f * l;
    mean_l += l;
    for (int p = 0; p < 3; ++p) {
      if (b.a != 0) xi[3 * (std::ptrdiff_t(b.a) - 1) + p] += kc * l * nv[p];
      if (b.b != 0) xi[3 * (std::ptrdiff_t(b.b) - 1) + p] -= kc * l * nv[p];
    }
  }
  mean_l /= double(net.bonds.size());
  res.xi_norm = xi.norm() / (k * mean_l * std::sqrt(double(n)));
  const double scale = with_law(net.law, [&](const auto& l) { return l.reduced(1.0, r_A); });
  res.K_affine = scale * affine / (9.0 * V);

  // Non-affine relaxation per unit strain: H w = -Xi. Skip the solve when Xi vanishes
  // (Bravais lattices: every particle is a centre of inversion).
  Eigen::VectorXd w = Eigen::VectorXd::Zero(dim);
  res.ok = true;
  const double xin = xi.norm();
  if (xin > 1e-14 * k * mean_l * std::sqrt(double(n))) {
    // solve in units of k: H/k is O(1)
    Eigen::SparseMatrix<double> H = stiffness_matrix(net, {}, pinned);
    H /= k;
    const Eigen::VectorXd rhs = -xi / k;
    const NonAffineSolve ns = solve_non_affine(H, rhs, w, opt, "linear_bulk_modulus");
    res.ok = ns.ok;
    res.solver = ns.solver;
    res.message = ns.message;
    res.cg_iterations = ns.cg_iterations;
    res.solve_residual = ns.residual;
  }
  // Partial moduli from the change of the pressure each contact type carries.
  auto wv = [&](std::uint32_t p) -> Vec3 {
    if (p == 0) return {};
    const std::ptrdiff_t o = 3 * (std::ptrdiff_t(p) - 1);
    return {w[o], w[o + 1], w[o + 2]};
  };
  std::array<double, 3> Kp{0, 0, 0};
  for (const auto& b : net.bonds) {
    const double l = norm(b.d0);
    const Vec3 nv = b.d0 / l;
    const double f = net.force(b, b.rest - l);
    const double kc = net.contact_stiffness(b, b.rest - l);
    const double dn = dot(nv, wv(b.a) - wv(b.b));
    Kp[b.type] += kc * l * l + 2.0 * f * l + (kc * l - f) * dn;
  }
  double Ksum = 0.0;
  for (int t = 0; t < 3; ++t) {
    res.K_part[t] = scale * Kp[t] / (9.0 * V);
    Ksum += Kp[t];
  }
  res.K_prime = Ksum / (9.0 * V);
  res.K = scale * res.K_prime;
  res.K_energy = scale * (affine + xi.dot(w)) / (9.0 * V);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

BulkModulus linear_bulk_modulus(const Snapshot& s, const LinearResponseOptions& opt) {
  const ContactNetwork net = build_contact_network(s, opt.min_contacts, opt.detector);
  const double rA = opt.r_A > 0 ? opt.r_A : reference_radius_A(s.radius, s.species);
  return linear_bulk_modulus(net, rA, opt);
}


namespace {
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat3 = Eigen::Matrix3d;

/// The symmetric strain of unit Voigt component b (engineering shear: eps_yz = eps_zy = 1/2).
Mat3 unit_strain(int b) {
  Mat3 e = Mat3::Zero();
  const int i = kVoigtPair[b][0], j = kVoigtPair[b][1];
  if (i == j) e(i, i) = 1.0;
  else e(i, j) = e(j, i) = 0.5;
  return e;
}
}  // namespace

IsotropicMeasures isotropic_measures(const Mat6& C) {
  IsotropicMeasures m;
  const Mat6 Cs = 0.5 * (C + C.transpose());
  double diag = 0, off = 0, shear = 0, block = 0;
  for (int a = 0; a < 3; ++a) {
    diag += Cs(a, a);
    shear += Cs(a + 3, a + 3);
    for (int b = 0; b < 3; ++b) block += C(a, b);
  }
  off = Cs(0, 1) + Cs(0, 2) + Cs(1, 2);
  m.K = block / 9.0;
  m.G = (diag - off + 3.0 * shear) / 15.0;
  m.G_pure_shear = (diag - off) / 6.0;
  m.G_simple_shear = shear / 3.0;
  m.zener = diag - off != 0.0 ? 2.0 * shear / (diag - off) : NAN;
  // Kelvin (Mandel) form: shear rows and columns times sqrt 2, so the norm is the tensor's
  Mat6 Ci = Mat6::Zero();
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) Ci(a, b) = m.K - 2.0 * m.G / 3.0;
    Ci(a, a) = m.K + 4.0 * m.G / 3.0;
    Ci(a + 3, a + 3) = m.G;
  }
  Eigen::Matrix<double, 6, 1> w;
  w << 1, 1, 1, std::sqrt(2.0), std::sqrt(2.0), std::sqrt(2.0);
  const Mat6 Wd = w.asDiagonal();
  const double nc = (Wd * Cs * Wd).norm();
  m.anisotropy = nc > 0 ? (Wd * (Cs - Ci) * Wd).norm() / nc : 0.0;
  return m;
}

ElasticTensor linear_elastic_tensor(const ContactNetwork& net, const LinearResponseOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  ElasticTensor res;
  res.volume = net.box.volume();
  res.particles = net.size();
  res.contacts = net.bonds.size();
  const double V = res.volume;
  const std::size_t n = net.size();
  // Reference stress sigma = (1/V) sum f l n n (compressive positive) and the Born term.
  Mat3 sigma = Mat3::Zero();
  Mat6 born = Mat6::Zero();
  double mean_l = 0.0;
  for (const auto& b : net.bonds) {
    const double l = norm(b.d0);
    const Vec3 nv = b.d0 / l;
    const double f = net.force(b, b.rest - l);
    const double kc = net.contact_stiffness(b, b.rest - l);
    mean_l += l;
    double nn[6];
    for (int a = 0; a < 6; ++a) nn[a] = nv[kVoigtPair[a][0]] * nv[kVoigtPair[a][1]];
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) sigma(p, q) += f * l * nv[p] * nv[q];
    const double c = kc * l * l + f * l;
    for (int a = 0; a < 6; ++a)
      for (int q = 0; q < 6; ++q) born(a, q) += c * nn[a] * nn[q];
  }
  sigma /= V;
  born /= V;
  for (int a = 0; a < 6; ++a) res.stress[a] = sigma(kVoigtPair[a][0], kVoigtPair[a][1]);
  res.P = sigma.trace() / 3.0;
  // Prestress term T(eps) = -(eps sigma + sigma eps) + sigma tr(eps), column by column.
  for (int q = 0; q < 6; ++q) {
    const Mat3 e = unit_strain(q);
    const Mat3 t = -(e * sigma + sigma * e) + sigma * e.trace();
    for (int a = 0; a < 6; ++a) res.C_affine(a, q) = born(a, q) + t(kVoigtPair[a][0], kVoigtPair[a][1]);
  }
  res.C = res.C_affine;
  res.C_energy = res.C_affine;
  res.ok = true;
  if (net.bonds.empty() || n < 2) {
    res.message = "no contact network (all particles are rattlers)";
  } else {
    mean_l /= double(net.bonds.size());
    const double k = net.stiffness;
    // Xi (one column per strain, particle 0 pinned): -dF_a/d eps = sum_c (+-) [(k_c l + f) n (n.eps n) - f eps n]
    const std::ptrdiff_t dim = 3 * std::ptrdiff_t(n - 1);
    Eigen::MatrixXd xi = Eigen::MatrixXd::Zero(dim, 6);
    for (const auto& b : net.bonds) {
      const double l = norm(b.d0);
      const Vec3 nv = b.d0 / l;
      const double f = net.force(b, b.rest - l);
      const double kc = net.contact_stiffness(b, b.rest - l);
      const Eigen::Vector3d ne(nv[0], nv[1], nv[2]);
      for (int q = 0; q < 6; ++q) {
        const Mat3 e = unit_strain(q);
        const Eigen::Vector3d en = e * ne;
        const Eigen::Vector3d x = (kc * l + f) * ne.dot(en) * ne - f * en;
        for (int p = 0; p < 3; ++p) {
          if (b.a != 0) xi(3 * (std::ptrdiff_t(b.a) - 1) + p, q) += x[p];
          if (b.b != 0) xi(3 * (std::ptrdiff_t(b.b) - 1) + p, q) -= x[p];
        }
      }
    }
    Eigen::MatrixXd w = Eigen::MatrixXd::Zero(dim, 6);
    // Bravais lattices: Xi vanishes (every particle is a centre of inversion), no solve
    if (xi.norm() > 1e-14 * k * mean_l * std::sqrt(double(n))) {
      Eigen::SparseMatrix<double> H = stiffness_matrix(net, {}, 0);
      H /= k;  // O(1) entries
      const Eigen::MatrixXd rhs = -xi / k;
      const NonAffineSolve ns = solve_non_affine(H, rhs, w, opt, "linear_elastic_tensor");
      res.ok = ns.ok;
      res.solver = ns.solver;
      res.message = ns.message;
      res.cg_iterations = ns.cg_iterations;
      res.solve_residual = ns.residual;
    }
    auto wv = [&](std::uint32_t p, int q) -> Eigen::Vector3d {
      if (p == 0) return Eigen::Vector3d::Zero();
      const std::ptrdiff_t o = 3 * (std::ptrdiff_t(p) - 1);
      return {w(o, q), w(o + 1, q), w(o + 2, q)};
    };
    // Stress route: the Cauchy stress change of the relaxation, per bond
    //   V d tau_ij = (k_c l + f) n_i n_j (n . du) - f (du_i n_j + n_i du_j),  du = w_a - w_b.
    Mat6 na = Mat6::Zero();
    for (const auto& b : net.bonds) {
      const double l = norm(b.d0);
      const Vec3 nv = b.d0 / l;
      const double f = net.force(b, b.rest - l);
      const double kc = net.contact_stiffness(b, b.rest - l);
      const Eigen::Vector3d ne(nv[0], nv[1], nv[2]);
      for (int q = 0; q < 6; ++q) {
        const Eigen::Vector3d du = wv(b.a, q) - wv(b.b, q);
        const double dn = ne.dot(du);
        for (int a = 0; a < 6; ++a) {
          const int i = kVoigtPair[a][0], j = kVoigtPair[a][1];
          na(a, q) += (kc * l + f) * ne[i] * ne[j] * dn - f * (du[i] * ne[j] + ne[i] * du[j]);
        }
      }
    }
    res.C = res.C_affine + na / V;
    res.C_energy = res.C_affine + (xi.transpose() * w) / V;
  }
  const IsotropicMeasures m = isotropic_measures(res.C);
  res.K = m.K;
  res.G = m.G;
  res.G_pure_shear = m.G_pure_shear;
  res.G_simple_shear = m.G_simple_shear;
  res.anisotropy = m.anisotropy;
  res.zener = m.zener;
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

ElasticTensor linear_elastic_tensor(const Snapshot& s, const LinearResponseOptions& opt) {
  return linear_elastic_tensor(build_contact_network(s, opt.min_contacts, opt.detector), opt);
}

nlohmann::json elastic_tensor_json(const ElasticTensor& E, const Material& material, double r_A) {
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  auto mat = [&](const Mat6& M) {
    nlohmann::json rows = nlohmann::json::array();
    for (int a = 0; a < 6; ++a) {
      nlohmann::json r = nlohmann::json::array();
      for (int b = 0; b < 6; ++b) r.push_back(num(M(a, b)));
      rows.push_back(r);
    }
    return rows;
  };
  const ContactLaw law = make_contact_law(material);
  auto reduced = [&](double x) { return with_law(law, [&](const auto& l) { return l.reduced(x, r_A); }); };
  nlohmann::json stress = nlohmann::json::array();
  for (double x : E.stress) stress.push_back(num(x));
  const bool ok = E.ok && E.C.allFinite();
  nlohmann::json j = {{"C", mat(E.C)},
                      {"C_affine", mat(E.C_affine)},
                      {"stress", stress},
                      {"P", num(E.P)},
                      {"p_n", num(reduced(E.P))},
                      {"K", num(E.K)},
                      {"G", num(E.G)},
                      {"G_pure_shear", num(E.G_pure_shear)},
                      {"G_simple_shear", num(E.G_simple_shear)},
                      {"K_reduced", num(reduced(E.K))},
                      {"G_reduced", num(reduced(E.G))},
                      {"anisotropy", num(E.anisotropy)},
                      {"zener", num(E.zener)},
                      {"r_A", r_A},
                      {"particles", E.particles},
                      {"contacts", E.contacts},
                      {"solver", E.solver},
                      {"solve_residual", num(E.solve_residual)},
                      {"energy_route_difference",
                       num((E.C - E.C_energy).cwiseAbs().maxCoeff() / std::max(E.C.cwiseAbs().maxCoeff(), 1e-300))},
                      {"ok", ok},
                      {"seconds", E.seconds}};
  if (!ok) j["message"] = E.message.empty() ? std::string("the tensor is not finite") : E.message;
  return j;
}


nlohmann::json linear_modulus_json(BulkModulus K, const Material& material, bool of_static_state) {
  if (K.ok && !std::isfinite(K.K)) {  // never "ok" without a number
    K.ok = false;
    K.message = "K is not a finite number";
  }
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  nlohmann::json j = {{"K", num(K.K)},
                      {"K_method", "linear"},  // states.csv's K_method: this K is always linear response
                      {"K_AA", num(K.K_part[0])},
                      {"K_AB", num(K.K_part[1])},
                      {"K_BB", num(K.K_part[2])},
                      {"K_affine", num(K.K_affine)},
                      {"K_prime", num(K.K_prime)},
                      {"P", num(K.P)},
                      {"p_n", num(with_law(make_contact_law(material), [&](const auto& l) { return l.reduced(K.P, K.r_A); }))},
                      {"modulus_ok", K.ok},
                      {"modulus_of_static_state", of_static_state},  // K means nothing for a state that fails
                      {"modulus_solver", K.solver},
                      {"modulus_seconds", K.seconds}};
  if (!K.ok) j["modulus_message"] = K.message;
  return j;
}

}  // namespace granmix
