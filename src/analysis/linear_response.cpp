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
    if (opt.solver != "auto" && opt.solver != "cg" && opt.solver != "ldlt")
      throw std::invalid_argument("linear_bulk_modulus: unknown solver '" + opt.solver + "' (expected auto, cg or ldlt)");
    bool solved = false;
    if (opt.solver == "cg" || opt.solver == "auto") {
      Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
      cg.setTolerance(opt.cg_tolerance);
      cg.setMaxIterations(int(std::max<std::ptrdiff_t>(1000, std::min<std::ptrdiff_t>(20 * dim, 200000))));
      cg.compute(H);
      w = cg.solve(rhs);
      res.cg_iterations = int(cg.iterations());
      solved = cg.info() == Eigen::Success;
      res.solver = "cg";
      if (!solved) res.message = "conjugate gradient did not converge";
    }
    if (!solved && (opt.solver == "ldlt" || opt.solver == "auto")) {
      Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
      res.solver = "ldlt";
      if (ldlt.info() != Eigen::Success) {
        res.message = "SimplicialLDLT factorisation failed (singular stiffness matrix: floppy modes?)";
      } else {
        w = ldlt.solve(rhs);
        solved = true;
        res.message.clear();
      }
    }
    res.ok = solved;
    res.solve_residual = (H * w - rhs).norm() / rhs.norm();
    if (res.ok && !(res.solve_residual < 1e-6)) {
      res.ok = false;
      res.message = "non-affine solve inaccurate (relative residual " + gtext(res.solve_residual) + ")";
    }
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
