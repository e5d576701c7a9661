// Equilibrium certificate: Newton solve of the frozen-contact force balance with KINSOL and
// KLU, using the analytic stiffness matrix of granmix/linear_response.hpp (docs/equilibrium.md).
#include <kinsol/kinsol.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunlinsol/sunlinsol_pcg.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <utility>

#include "granmix/detector.hpp"
#include "granmix/kinsol_certificate.hpp"
#include "granmix/number_text.hpp"

namespace granmix {

namespace {

const char* kinsol_flag_name(int flag) {
  switch (flag) {
    case KIN_SUCCESS: return "KIN_SUCCESS";
    case KIN_INITIAL_GUESS_OK: return "KIN_INITIAL_GUESS_OK";
    case KIN_STEP_LT_STPTOL: return "KIN_STEP_LT_STPTOL";
    case KIN_WARNING: return "KIN_WARNING";
    case KIN_MEM_NULL: return "KIN_MEM_NULL";
    case KIN_ILL_INPUT: return "KIN_ILL_INPUT";
    case KIN_NO_MALLOC: return "KIN_NO_MALLOC";
    case KIN_MEM_FAIL: return "KIN_MEM_FAIL";
    case KIN_LINESEARCH_NONCONV: return "KIN_LINESEARCH_NONCONV";
    case KIN_MAXITER_REACHED: return "KIN_MAXITER_REACHED";
    case KIN_MXNEWT_5X_EXCEEDED: return "KIN_MXNEWT_5X_EXCEEDED";
    case KIN_LINESEARCH_BCFAIL: return "KIN_LINESEARCH_BCFAIL";
    case KIN_LINSOLV_NO_RECOVERY: return "KIN_LINSOLV_NO_RECOVERY";
    case KIN_LINIT_FAIL: return "KIN_LINIT_FAIL";
    case KIN_LSETUP_FAIL: return "KIN_LSETUP_FAIL";
    case KIN_LSOLVE_FAIL: return "KIN_LSOLVE_FAIL";
    case KIN_SYSFUNC_FAIL: return "KIN_SYSFUNC_FAIL";
    case KIN_FIRST_SYSFUNC_ERR: return "KIN_FIRST_SYSFUNC_ERR";
    case KIN_REPTD_SYSFUNC_ERR: return "KIN_REPTD_SYSFUNC_ERR";
    case KIN_VECTOROP_ERR: return "KIN_VECTOROP_ERR";
    case KIN_CONTEXT_ERR: return "KIN_CONTEXT_ERR";
    default: return "KIN_UNKNOWN_FLAG";
  }
}

/// Owns every SUNDIALS object of one solve (freed in reverse order, also on exceptions).
struct KinsolObjects {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr, uscale = nullptr, fscale = nullptr;
  SUNMatrix J = nullptr;
  SUNLinearSolver LS = nullptr;
  void* mem = nullptr;
  KinsolObjects() {
    if (SUNContext_Create(nullptr, &ctx) != 0) throw std::runtime_error("SUNContext_Create failed");
  }
  ~KinsolObjects() {
    if (mem) KINFree(&mem);
    if (LS) SUNLinSolFree(LS);
    if (J) SUNMatDestroy(J);
    if (fscale) N_VDestroy(fscale);
    if (uscale) N_VDestroy(uscale);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }
  KinsolObjects(const KinsolObjects&) = delete;
  KinsolObjects& operator=(const KinsolObjects&) = delete;
};

/// The problem in KINSOL's units: unknowns y = u / <delta> of the particles 1..n-1 (particle 0
/// pinned), equations G = -F / <|f_c|> (the energy gradient, so that the Jacobian dG/dy = H / k
/// is symmetric positive definite for a stable packing, as PCG needs).
struct Problem {
  const ContactNetwork* net;
  double delta;  // <delta>, m
  double fbar;   // <|f_c|>, N
  std::vector<Vec3> u;
  std::vector<Vec3> F;
  /// fixed external force per particle (N): the rattler loads minus their mean (empty: none)
  std::vector<Vec3> load;
  std::string last_error;
  // matrix-free Jacobian: per bond n, (k_c + g)/k and g/k with g = f/l and k_c the law's
  // tangent stiffness, k = ContactNetwork::stiffness, at the current iterate
  struct Lin {
    Vec3 n;
    double a, g;
  };
  std::vector<Lin> lin;
  std::vector<Eigen::Matrix3d> block_inv;  // block-Jacobi preconditioner (particles 1..n-1)
  long linear_setups = 0;

  /// F = bond forces + the fixed loads at the current u
  void forces() {
    network_forces(*net, u, F);
    for (std::size_t p = 0; p < load.size(); ++p) F[p] += load[p];
  }
  /// max_a |F_a| / <|f_c|> at the current u (all particles, the pinned one included)
  double residual() {
    forces();
    double m = 0.0;
    for (const auto& f : F) m = std::max(m, norm(f));
    return m / fbar;
  }
  void unpack(const double* y) {
    u[0] = {};
    for (std::size_t p = 1; p < u.size(); ++p) {
      const double* q = y + 3 * (p - 1);
      u[p] = {delta * q[0], delta * q[1], delta * q[2]};
    }
  }
  void linearise(const double* y) {
    unpack(y);
    const double k = net->stiffness;
    const bool linear = std::holds_alternative<LinearSpringDashpot>(net->law);
    lin.resize(net->bonds.size());
    for (std::size_t c = 0; c < lin.size(); ++c) {
      const auto& b = net->bonds[c];
      const Vec3 d = b.d0 + u[b.a] - u[b.b];
      const double l = norm(d);
      if (linear) {  // k_c = k: written so, the rounding of the linear law's certificates stays
        const double g = (b.rest - l) / l;  // f / (k l)
        lin[c] = {d / l, 1.0 + g, g};
      } else {
        const double g = net->force(b, b.rest - l) / (k * l);
        lin[c] = {d / l, net->contact_stiffness(b, b.rest - l) / k + g, g};
      }
    }
  }
  /// out = (H / k) v for the reduced (pinned) vectors.
  void apply(const double* v, double* out) const {
    const std::size_t dim = 3 * (u.size() - 1);
    std::fill(out, out + dim, 0.0);
    auto at = [&](std::uint32_t p) -> Vec3 {
      return p == 0 ? Vec3{} : Vec3{v[3 * (p - 1)], v[3 * (p - 1) + 1], v[3 * (p - 1) + 2]};
    };
    for (std::size_t c = 0; c < lin.size(); ++c) {
      const auto& b = net->bonds[c];
      const Lin& L = lin[c];
      const Vec3 dv = at(b.a) - at(b.b);
      // K_c / k = (k_c / k + g) n n^T - g I
      const Vec3 t = (L.a * dot(L.n, dv)) * L.n - L.g * dv;
      if (b.a != 0)
        for (int q = 0; q < 3; ++q) out[3 * (b.a - 1) + q] += t[q];
      if (b.b != 0)
        for (int q = 0; q < 3; ++q) out[3 * (b.b - 1) + q] -= t[q];
    }
  }
  void build_preconditioner() {
    const std::size_t n = u.size();
    std::vector<Eigen::Matrix3d> blk(n, Eigen::Matrix3d::Zero());
    for (std::size_t c = 0; c < lin.size(); ++c) {
      const auto& b = net->bonds[c];
      const Lin& L = lin[c];
      Eigen::Matrix3d K;
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q) K(p, q) = L.a * L.n[p] * L.n[q] - (p == q ? L.g : 0.0);
      blk[b.a] += K;
      blk[b.b] += K;
    }
    block_inv.resize(n);
    for (std::size_t p = 1; p < n; ++p) {
      Eigen::LLT<Eigen::Matrix3d> llt(blk[p]);
      if (llt.info() == Eigen::Success) {
        block_inv[p] = llt.solve(Eigen::Matrix3d::Identity());
      } else {  // not positive definite: fall back to the inverse absolute diagonal
        block_inv[p] = Eigen::Matrix3d::Zero();
        for (int q = 0; q < 3; ++q) block_inv[p](q, q) = 1.0 / std::max(std::abs(blk[p](q, q)), 1e-12);
      }
    }
  }
};

int kin_func(N_Vector yv, N_Vector gv, void* data) {
  auto* pb = static_cast<Problem*>(data);
  pb->unpack(N_VGetArrayPointer(yv));
  pb->forces();
  double* g = N_VGetArrayPointer(gv);
  const double inv = -1.0 / pb->fbar;
  for (std::size_t p = 1; p < pb->F.size(); ++p)
    for (int c = 0; c < 3; ++c) {
      g[3 * (p - 1) + c] = pb->F[p][c] * inv;
      if (!std::isfinite(g[3 * (p - 1) + c])) return 1;  // recoverable: the line search backs off
    }
  return 0;
}

/// Sparse Jacobian for KLU: dG/dy = H / k (CSC; H is symmetric, so CSC = CSR).
int kin_jac(N_Vector yv, N_Vector, SUNMatrix J, void* data, N_Vector, N_Vector) {
  auto* pb = static_cast<Problem*>(data);
  pb->unpack(N_VGetArrayPointer(yv));
  const Eigen::SparseMatrix<double> H = stiffness_matrix(*pb->net, pb->u, 0);
  if (H.nonZeros() > SUNSparseMatrix_NNZ(J)) return -1;
  sunindextype* colptr = SUNSparseMatrix_IndexPointers(J);
  sunindextype* rowind = SUNSparseMatrix_IndexValues(J);
  double* val = SUNSparseMatrix_Data(J);
  const auto n = H.outerSize();
  const int* op = H.outerIndexPtr();
  const int* ip = H.innerIndexPtr();
  const double* vp = H.valuePtr();
  for (Eigen::Index c = 0; c <= n; ++c) colptr[c] = op[c];
  const double s = 1.0 / pb->net->stiffness;
  for (Eigen::Index e = 0; e < H.nonZeros(); ++e) {
    rowind[e] = ip[e];
    val[e] = s * vp[e];
  }
  ++pb->linear_setups;
  return 0;
}

/// Matrix-free J v with the analytic Jacobian (PCG path).
int kin_jtimes(N_Vector v, N_Vector Jv, N_Vector yv, booleantype* new_y, void* data) {
  auto* pb = static_cast<Problem*>(data);
  if (*new_y) {
    pb->linearise(N_VGetArrayPointer(yv));
    *new_y = SUNFALSE;
  }
  pb->apply(N_VGetArrayPointer(v), N_VGetArrayPointer(Jv));
  return 0;
}

int kin_psetup(N_Vector yv, N_Vector, N_Vector, N_Vector, void* data) {
  auto* pb = static_cast<Problem*>(data);
  pb->linearise(N_VGetArrayPointer(yv));
  pb->build_preconditioner();
  ++pb->linear_setups;
  return 0;
}

int kin_psolve(N_Vector, N_Vector, N_Vector, N_Vector, N_Vector vv, void* data) {
  auto* pb = static_cast<Problem*>(data);
  double* v = N_VGetArrayPointer(vv);
  for (std::size_t p = 1; p < pb->u.size(); ++p) {
    double* q = v + 3 * (p - 1);
    const Eigen::Vector3d r = pb->block_inv[p] * Eigen::Vector3d(q[0], q[1], q[2]);
    q[0] = r[0];
    q[1] = r[1];
    q[2] = r[2];
  }
  return 0;
}

void kin_err(int, const char* module, const char* function, char* msg, void* data) {
  auto* pb = static_cast<Problem*>(data);
  pb->last_error = std::string(module ? module : "") + "/" + (function ? function : "") + ": " + (msg ? msg : "");
}

void check(int flag, const char* what) {
  if (flag < 0) throw std::runtime_error(std::string("KINSOL setup: ") + what + " failed (flag " + std::to_string(flag) + ")");
}

}  // namespace

NewtonResult solve_force_balance(const ContactNetwork& net, const NewtonOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  NewtonResult res;
  const std::size_t n = net.size();
  res.u.assign(n, Vec3{});
  if (n < 2 || net.bonds.empty()) {
    res.flag_name = "NO_NETWORK";
    res.message = "no contact network: every particle is a rattler";
    return res;
  }
  Problem pb;
  pb.net = &net;
  pb.delta = net.mean_overlap();
  pb.fbar = net.mean_force();
  pb.u.assign(n, Vec3{});
  pb.F.assign(n, Vec3{});
  if (!(pb.delta > 0)) throw std::invalid_argument("solve_force_balance: mean overlap must be > 0");
  // The rattlers' contacts with non-rattlers enter as fixed external loads L_a: the relaxed
  // state was balanced with them (FIRE sees every contact), so leaving them out makes a
  // well-relaxed state look unbalanced by about the rattler force. The input residual uses
  // the loads as they are (it is the full contact law's force on each non-rattler). The
  // Jacobian does not change (the loads are fixed: rattlers do not move and the stiffness of
  // their contacts is left out, as before). Their sum is minus the rattlers' own net force and
  // cannot be balanced by the non-rattlers with the translation pinned (sum_a F_a = sum_a L_a
  // for any u); KINSOL therefore solves with L_a - <L>, the least-squares projection onto
  // balanceable loads, and the uniform remainder |<L>| is reported (load_mean).
  if (opt.rattler_loads && net.rattler_load.size() == n) {
    Vec3 mean{};
    for (const auto& l : net.rattler_load) {
      mean += l;
      res.rattler_load = std::max(res.rattler_load, norm(l) / pb.fbar);
    }
    mean = mean / double(n);
    res.load_mean = norm(mean) / pb.fbar;
    pb.load = net.rattler_load;
    res.residual_before = pb.residual();
    for (auto& l : pb.load) l -= mean;
  } else {
    res.residual_before = pb.residual();
  }

  const sunindextype dim = sunindextype(3 * (n - 1));
  KinsolObjects k;
  k.y = N_VNew_Serial(dim, k.ctx);
  k.uscale = N_VNew_Serial(dim, k.ctx);
  k.fscale = N_VNew_Serial(dim, k.ctx);
  if (!k.y || !k.uscale || !k.fscale) throw std::runtime_error("KINSOL: N_VNew_Serial failed");
  N_VConst(0.0, k.y);
  // The unknowns start at zero, so KINSOL's default largest step (1000 x the scaled norm of the
  // initial guess) is meaningless, and KINSOL raises any mxnewtstep below 1 to 1 (KINSolInit).
  // The bound is therefore put into the unknowns' scale: with D_u = 1 / (max_step sqrt(dim))
  // and mxnewtstep = 1, a step is limited to an rms displacement of max_step <delta> per
  // coordinate. The scaled step tolerance is converted the same way.
  const double step_scale = opt.max_step * std::sqrt(double(dim));
  if (!(step_scale > 0)) throw std::invalid_argument("solve_force_balance: max_step must be > 0");
  N_VConst(1.0 / step_scale, k.uscale);
  N_VConst(1.0, k.fscale);
  const std::string solver =
      opt.linear_solver == "auto" ? (dim <= sunindextype(opt.auto_klu_max_unknowns) ? "klu" : "pcg") : opt.linear_solver;
  if (solver == "klu") {
    // pattern of the Jacobian: the bonds are fixed, so nnz is that of H at u = 0
    const sunindextype nnz = sunindextype(stiffness_matrix(net, {}, 0).nonZeros());
    k.J = SUNSparseMatrix(dim, dim, std::max<sunindextype>(nnz, 1), CSC_MAT, k.ctx);
    if (!k.J) throw std::runtime_error("KINSOL: SUNSparseMatrix failed");
    k.LS = SUNLinSol_KLU(k.y, k.J, k.ctx);
    if (!k.LS) throw std::runtime_error("KINSOL: SUNLinSol_KLU failed");
    // KLU's default fill-reducing ordering is COLAMD (for unsymmetric circuit matrices); the
    // stiffness matrix is symmetric and mesh-like, where AMD gives less fill (2x faster at N = 1050).
    if (opt.klu_ordering != "amd" && opt.klu_ordering != "colamd")
      throw std::invalid_argument("solve_force_balance: klu_ordering must be amd or colamd");
    if (SUNLinSol_KLUSetOrdering(k.LS, opt.klu_ordering == "amd" ? 0 : 1) != 0)
      throw std::runtime_error("KINSOL: SUNLinSol_KLUSetOrdering failed");
  } else if (solver == "pcg") {
    k.LS = SUNLinSol_PCG(k.y, SUN_PREC_LEFT, int(std::min<sunindextype>(dim, opt.pcg_max_iterations)), k.ctx);
    if (!k.LS) throw std::runtime_error("KINSOL: SUNLinSol_PCG failed");
  } else {
    throw std::invalid_argument("solve_force_balance: linear_solver must be auto, klu or pcg");
  }
  res.linear_solver = solver;
  k.mem = KINCreate(k.ctx);
  if (!k.mem) throw std::runtime_error("KINSOL: KINCreate failed");
  check(KINSetErrHandlerFn(k.mem, kin_err, &pb), "KINSetErrHandlerFn");
  check(KINInit(k.mem, kin_func, k.y), "KINInit");
  check(KINSetUserData(k.mem, &pb), "KINSetUserData");
  check(KINSetLinearSolver(k.mem, k.LS, k.J), "KINSetLinearSolver");
  if (solver == "klu") {
    check(KINSetJacFn(k.mem, kin_jac), "KINSetJacFn");
  } else {
    check(KINSetJacTimesVecFn(k.mem, kin_jtimes), "KINSetJacTimesVecFn");
    check(KINSetPreconditioner(k.mem, kin_psetup, kin_psolve), "KINSetPreconditioner");
    // A certificate starts next to the solution: solve each Newton system to a fixed relative
    // accuracy (the default Eisenstat-Walker forcing starts at eta = 0.5, which near jamming,
    // where H is ill-conditioned, gives steps the line search rejects).
    check(KINSetEtaForm(k.mem, KIN_ETACONSTANT), "KINSetEtaForm");
    check(KINSetEtaConstValue(k.mem, opt.pcg_eta), "KINSetEtaConstValue");
  }
  check(KINSetScaledStepTol(k.mem, opt.step_tol / step_scale), "KINSetScaledStepTol");
  check(KINSetMaxNewtonStep(k.mem, 1.0), "KINSetMaxNewtonStep");
  check(KINSetNumMaxIters(k.mem, opt.max_iterations), "KINSetNumMaxIters");
  check(KINSetMaxSetupCalls(k.mem, 1), "KINSetMaxSetupCalls");  // exact Newton: fresh Jacobian every iteration

  // Rounding floor of the residual: each bond force k (R - l) carries an error ~ eps_mach l,
  // i.e. eps_mach <l> / <delta> relative to <|f_c|> (5e-11 at delta/l = 4e-6, a packing near
  // jamming); an ftol below ~10x that cannot be met and only makes the line search fail.
  double mean_l = 0.0;
  for (const auto& b : net.bonds) mean_l += norm(b.d0);
  mean_l /= double(net.bonds.size());
  res.ftol_used = std::max(opt.ftol, 10.0 * std::numeric_limits<double>::epsilon() * mean_l / pb.delta);
  double fnormtol = res.ftol_used / std::sqrt(3.0);
  check(KINSetFuncNormTol(k.mem, fnormtol), "KINSetFuncNormTol");
  // KINSOL's test covers the unpinned particles only; the pinned one carries minus the sum of
  // their forces (~ sqrt(n) ftol after an inexact PCG solve). While the full residual is above
  // ftol, KINSol is entered again from its result with a proportionally tighter tolerance.
  for (int attempt = 0;; ++attempt) {
    res.flag = KINSol(k.mem, k.y, opt.line_search ? KIN_LINESEARCH : KIN_NONE, k.uscale, k.fscale);
    long it = 0, fe = 0, li = 0;
    KINGetNumNonlinSolvIters(k.mem, &it);
    KINGetNumFuncEvals(k.mem, &fe);
    if (solver == "pcg") KINGetNumLinIters(k.mem, &li);
    res.iterations += it;
    res.function_evals += fe;
    res.linear_iterations += li;
    pb.unpack(N_VGetArrayPointer(k.y));
    res.residual_after = pb.residual();
    const bool ok = res.flag == KIN_SUCCESS || res.flag == KIN_INITIAL_GUESS_OK || res.flag == KIN_STEP_LT_STPTOL;
    if (!ok || !(res.residual_after > res.ftol_used) || attempt == 3) break;
    fnormtol *= std::max(0.01, 0.5 * res.ftol_used / res.residual_after);
    check(KINSetFuncNormTol(k.mem, fnormtol), "KINSetFuncNormTol");
  }
  res.flag_name = kinsol_flag_name(res.flag);
  res.message = pb.last_error;
  res.jacobian_evals = pb.linear_setups;
  // remove the rigid translation that the pin introduced
  Vec3 mean{};
  for (const auto& v : pb.u) mean += v;
  mean = mean / double(n);
  double cmax = 0.0;
  for (std::size_t p = 0; p < n; ++p) {
    res.u[p] = pb.u[p] - mean;
    cmax = std::max(cmax, norm(res.u[p]));
  }
  res.correction = cmax / pb.delta;
  for (const auto& b : net.bonds)
    if (b.rest - norm(b.d0 + pb.u[b.a] - pb.u[b.b]) < 0) ++res.bonds_opened;
  const bool ok_flag = res.flag == KIN_SUCCESS || res.flag == KIN_INITIAL_GUESS_OK || res.flag == KIN_STEP_LT_STPTOL;
  res.converged = ok_flag && std::isfinite(res.residual_after) && res.residual_after <= res.ftol_used;
  if (ok_flag && !res.converged && res.message.empty())
    res.message = "KINSOL stopped (" + res.flag_name + ") with residual " + gtext(res.residual_after) +
                  " above ftol " + gtext(res.ftol_used);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // auto: when PCG fails (e.g. an indefinite H far from equilibrium), retry with KLU
  if (!res.converged && opt.linear_solver == "auto" && solver == "pcg" &&
      dim <= sunindextype(opt.auto_klu_fallback_max_unknowns)) {
    NewtonOptions o = opt;
    o.linear_solver = "klu";
    NewtonResult r2 = solve_force_balance(net, o);
    r2.message = "pcg: " + res.flag_name + (res.message.empty() ? "" : " (" + res.message + ")") + "; retried with klu" +
                 (r2.message.empty() ? "" : ": " + r2.message);
    r2.seconds += res.seconds;
    return r2;
  }
  return res;
}

// ---------------------------------------------------------------------------------------------

Certifier kinsol_certifier(CertificateOptions opt) {
  return [opt](const Snapshot& s, bool want_polished) {
    CertificateOptions o = opt;
    o.keep_positions = want_polished;
    Certificate c = certify_equilibrium(s, o);
    CertifyResult r;
    r.columns = c.attributes("eq_");
    // what a tighter relaxation can cure: the input residual or the Newton correction (which
    // shrinks with the residual); not a missing network or a kinetic energy
    r.relax_further = !c.passes && c.contacts > 0 &&
                      (!(c.residual_before < o.residual_tol) || !(c.correction < o.correction_tol));
    if (want_polished && c.converged) r.polished = std::move(c.positions);
    return r;
  };
}

std::map<std::string, double> Certificate::attributes(const std::string& p) const {
  return {
      {p + "passes", passes ? 1.0 : 0.0},
      {p + "converged", converged ? 1.0 : 0.0},
      {p + "kinsol_flag", double(kinsol_flag)},
      {p + "iterations", double(iterations)},
      {p + "residual_before", residual_before},
      {p + "residual_after", residual_after},
      {p + "correction", correction},
      {p + "newton_ftol", newton_ftol},
      {p + "mean_overlap", mean_overlap},
      {p + "kinetic_ratio", kinetic_ratio},
      {p + "rattler_force", rattler_force},
      {p + "rattler_load", rattler_load},
      {p + "non_rattlers", double(non_rattlers)},
      {p + "contacts", double(contacts)},
      {p + "contacts_opened", double(contacts_opened)},
      {p + "contacts_closed", double(contacts_closed)},
      {p + "rattler_contacts_changed", double(rattler_contacts_changed)},
      {p + "seconds", seconds},
  };
}

namespace {

Certificate certify_impl(const Snapshot& s, double kinetic_energy, const CertificateOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  s.validate();
  Certificate c;
  c.particles = s.size();
  const ContactNetwork net = build_contact_network(s, opt.min_contacts, opt.detector);
  c.non_rattlers = net.size();
  c.contacts = net.bonds.size();
  c.mean_overlap = net.mean_overlap();
  c.mean_force = net.mean_force();
  c.rattler_force = c.mean_force > 0 ? net.rattler_force_max / c.mean_force : 0.0;
  // elastic energy of every contact of the input, for the kinetic-energy ratio
  std::vector<Vec3> xw(s.position.size());
  for (std::size_t i = 0; i < xw.size(); ++i) xw[i] = s.box.wrap(s.position[i]);
  double epot = 0.0;
  {
    auto det = make_detector(opt.detector);
    with_law(net.law, [&](const auto& law) {
      for (const auto& ct : find_contacts(*det, s.box, xw, s.radius))
        epot += law.potential(ct.overlap, effective_radius(s.radius[ct.i], s.radius[ct.j]));
    });
  }
  c.kinetic_ratio = kinetic_energy > 0 ? (epot > 0 ? kinetic_energy / epot : INFINITY) : 0.0;

  if (net.size() < 2 || net.bonds.empty()) {
    c.reason = "no contact network: every particle is a rattler";
    c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return c;
  }
  const NewtonResult nr = solve_force_balance(net, opt.newton);
  c.converged = nr.converged;
  c.kinsol_flag = nr.flag;
  c.kinsol_flag_name = nr.flag_name;
  c.iterations = nr.iterations;
  c.linear_iterations = nr.linear_iterations;
  c.residual_before = nr.residual_before;
  c.residual_after = nr.residual_after;
  c.rattler_load = nr.rattler_load;
  c.rattler_load_mean = nr.load_mean;
  c.correction = nr.correction;
  c.newton_ftol = nr.ftol_used;

  // polished positions (input order) and the contact changes they imply
  std::vector<Vec3> pos = xw;
  for (std::size_t p = 0; p < net.size(); ++p) pos[net.particle[p]] = s.box.wrap(net.x0[p] + nr.u[p]);
  {
    // contact changes among non-rattlers (the network) and, separately, of contacts that touch
    // a rattler (FIRE leaves rattler overlaps of ~ residual x <delta>, which flicker at any
    // correction and mean nothing for the network)
    auto det = make_detector(opt.detector);
    using Key = std::pair<std::uint32_t, std::uint32_t>;
    auto split = [&](const std::vector<Contact>& cs, std::set<Key>& nr_set, std::set<Key>& r_set) {
      for (const auto& ct : cs) {
        const bool both = net.local[ct.i] >= 0 && net.local[ct.j] >= 0;
        (both ? nr_set : r_set).insert({ct.i, ct.j});
      }
    };
    std::set<Key> nb, rb, na, ra;
    split(find_contacts(*det, s.box, xw, s.radius), nb, rb);
    split(find_contacts(*det, s.box, pos, s.radius), na, ra);
    for (const auto& pr : nb) c.contacts_opened += !na.count(pr);
    for (const auto& pr : na) c.contacts_closed += !nb.count(pr);
    for (const auto& pr : rb) c.rattler_contacts_changed += !ra.count(pr);
    for (const auto& pr : ra) c.rattler_contacts_changed += !rb.count(pr);
  }
  if (opt.keep_positions && nr.converged) c.positions = std::move(pos);

  std::string why;
  auto add = [&](const std::string& w) { why += (why.empty() ? "" : "; ") + w; };
  if (!nr.converged)
    add("KINSOL did not converge (" + nr.flag_name + (nr.message.empty() ? "" : ": " + nr.message) + ")");
  if (!(nr.residual_before < opt.residual_tol))
    add("force residual " + gtext(nr.residual_before) + " >= tolerance " + gtext(opt.residual_tol));
  if (!(nr.correction < opt.correction_tol))
    add("Newton correction " + gtext(nr.correction) + " <delta> >= tolerance " + gtext(opt.correction_tol));
  if (opt.kinetic_tol >= 0 && !(c.kinetic_ratio <= opt.kinetic_tol))
    add("kinetic/potential energy " + gtext(c.kinetic_ratio) + " > tolerance " + gtext(opt.kinetic_tol));
  c.reason = why;
  c.passes = why.empty();
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

}  // namespace

Certificate certify_equilibrium(const Snapshot& s, const CertificateOptions& opt) {
  double ekin = 0.0;
  if (!s.velocity.empty())
    for (std::size_t i = 0; i < s.size(); ++i) ekin += 0.5 * s.material.mass(s.radius[i]) * norm2(s.velocity[i]);
  return certify_impl(s, ekin, opt);
}

Certificate certify_equilibrium(const System& sys, const CertificateOptions& opt) {
  return certify_impl(sys.snapshot(), sys.kinetic_energy(), opt);
}

void apply_positions(System& sys, std::span<const Vec3> x) {
  Particles& p = sys.particles;
  if (x.size() != p.size()) throw std::invalid_argument("apply_positions: wrong number of positions");
  for (std::size_t k = 0; k < p.size(); ++k) {
    p.position[k] = sys.box.wrap(x[std::size_t(p.id[k])]);
    p.velocity[k] = {};
  }
  sys.neighbor_list().invalidate();
  sys.compute_forces();
}


nlohmann::json certificate_json(const Certificate& c) {
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  const nlohmann::json j = {{"passes", c.passes},
                {"converged", c.converged},
                {"kinsol_flag", c.kinsol_flag_name},
                {"iterations", c.iterations},
                {"linear_iterations", c.linear_iterations},
                {"residual_before", num(c.residual_before)},
                {"residual_after", num(c.residual_after)},
                {"correction", num(c.correction)},
                {"newton_ftol", num(c.newton_ftol)},
                {"mean_overlap", num(c.mean_overlap)},
                {"kinetic_ratio", num(c.kinetic_ratio)},
                {"rattler_force", num(c.rattler_force)},
                {"rattler_load", num(c.rattler_load)},
                {"rattler_load_mean", num(c.rattler_load_mean)},
                {"particles", c.particles},
                {"non_rattlers", c.non_rattlers},
                {"contacts", c.contacts},
                {"contacts_opened", c.contacts_opened},
                {"contacts_closed", c.contacts_closed},
                {"rattler_contacts_changed", c.rattler_contacts_changed},
                {"certificate_seconds", c.seconds},
                {"reason", c.reason}};
  return j;
}

}  // namespace granmix
