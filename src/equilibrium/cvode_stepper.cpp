// CVODE behind the Stepper interface: reference solutions of small problems (docs/equilibrium.md).
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_spgmr.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "granmix/cvode_stepper.hpp"

namespace granmix {

struct CvodeStepper::Impl {
  CvodeOptions opt;
  SUNContext ctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr, atol = nullptr;
  SUNNonlinearSolver nls = nullptr;
  SUNLinearSolver ls = nullptr;
  std::size_t n = 0;             // particles the memory was built for
  bool ready = false;            // history valid
  System* sys = nullptr;         // the system of the current rhs evaluations
  std::vector<Vec3> xref;        // positions at (re)initialisation, by id (unwrapped frame)
  Vec3 L0;                       // box lengths at t0
  Vec3 rate;                     // strain rate (constant between re-initialisations)
  double t0 = 0.0;               // time at (re)initialisation
  double t = 0.0;                // time of the last returned state
  std::vector<Vec3> wrote_x, wrote_v;  // state written into the System, by id
  struct RootPair {
    std::size_t i, j;  // ids
    double cut;        // r_i + r_j
  };
  std::vector<RootPair> roots;   // contact events watched during the current step()
  long events_total = 0;
  long steps_total = 0, rhs_total = 0, steps_base = 0, rhs_base = 0;
  std::string last_error;

  explicit Impl(CvodeOptions o) : opt(std::move(o)) {
    if (opt.method != "adams" && opt.method != "bdf")
      throw std::invalid_argument("cvode: unknown method '" + opt.method + "' (expected adams or bdf)");
    if (!(opt.rtol > 0)) throw std::invalid_argument("cvode: rtol must be > 0");
    if (SUNContext_Create(nullptr, &ctx) != 0) throw std::runtime_error("SUNContext_Create failed");
  }
  ~Impl() {
    free_solver();
    if (ctx) SUNContext_Free(&ctx);
  }
  void free_solver() {
    collect_stats();
    if (mem) CVodeFree(&mem);
    if (nls) SUNNonlinSolFree(nls);
    if (ls) SUNLinSolFree(ls);
    if (y) N_VDestroy(y);
    if (atol) N_VDestroy(atol);
    mem = nullptr; nls = nullptr; ls = nullptr; y = nullptr; atol = nullptr;
    n = 0;
    ready = false;
  }
  void collect_stats() {
    if (!mem) return;
    long s = 0, r = 0;
    CVodeGetNumSteps(mem, &s);
    CVodeGetNumRhsEvals(mem, &r);
    steps_base += s - steps_seen;
    rhs_base += r - rhs_seen;
    steps_seen = s;
    rhs_seen = r;
  }
  long steps_seen = 0, rhs_seen = 0;

  Vec3 box_at(double tt) const {
    const double dt = tt - t0;
    return {L0.x * std::exp(rate.x * dt), L0.y * std::exp(rate.y * dt), L0.z * std::exp(rate.z * dt)};
  }
  bool deforming() const { return rate.x != 0 || rate.y != 0 || rate.z != 0; }

  /// Writes y into the System (by id) at time tt.
  void scatter(double tt, const double* yy) {
    Particles& p = sys->particles;
    if (deforming()) sys->box.set_lengths(box_at(tt));
    const double* yv = yy + 3 * n;
    for (std::size_t s = 0; s < n; ++s) {
      const std::size_t i = std::size_t(p.id[s]);
      const Vec3 x = xref[i] + Vec3{yy[3 * i], yy[3 * i + 1], yy[3 * i + 2]};
      p.position[s] = sys->box.wrap(x);
      p.velocity[s] = {yv[3 * i], yv[3 * i + 1], yv[3 * i + 2]};
    }
  }

  static int rhs(double tt, N_Vector yv, N_Vector ydot, void* data) {
    auto* im = static_cast<Impl*>(data);
    const double* yy = N_VGetArrayPointer(yv);
    double* yd = N_VGetArrayPointer(ydot);
    const std::size_t n = im->n;
    im->scatter(tt, yy);
    try {
      im->sys->compute_forces();  // read back by id (storage order is the System's business)
    } catch (const std::exception& e) {
      im->last_error = e.what();
      return -1;
    }
    const Particles& p = im->sys->particles;
    const bool def = im->deforming();
    for (std::size_t s = 0; s < n; ++s) {
      const std::size_t i = std::size_t(p.id[s]);
      const Vec3 v{yy[3 * n + 3 * i], yy[3 * n + 3 * i + 1], yy[3 * n + 3 * i + 2]};
      Vec3 dx = v;
      if (def) dx += cmul(im->rate, im->xref[i] + Vec3{yy[3 * i], yy[3 * i + 1], yy[3 * i + 2]});
      const Vec3 a = p.inv_mass[s] * p.force[s];
      for (int c = 0; c < 3; ++c) {
        yd[3 * i + c] = dx[c];
        yd[3 * n + 3 * i + c] = a[c];
        if (!std::isfinite(a[c])) return 1;  // recoverable: CVODE retries with a smaller step
      }
    }
    return 0;
  }

  /// Root functions g = |d_ij| - (r_i + r_j): zero when a contact starts or ends.
  static int rootfn(double tt, N_Vector yv, double* g, void* data) {
    auto* im = static_cast<Impl*>(data);
    const double* yy = N_VGetArrayPointer(yv);
    const Box box(im->deforming() ? im->box_at(tt) : im->L0);
    for (std::size_t r = 0; r < im->roots.size(); ++r) {
      const auto& rp = im->roots[r];
      const Vec3 xi = im->xref[rp.i] + Vec3{yy[3 * rp.i], yy[3 * rp.i + 1], yy[3 * rp.i + 2]};
      const Vec3 xj = im->xref[rp.j] + Vec3{yy[3 * rp.j], yy[3 * rp.j + 1], yy[3 * rp.j + 2]};
      g[r] = norm(box.minimum_image(xi - xj)) - rp.cut;
    }
    return 0;
  }

  /// Watches the pairs of the System's current neighbour list (ids).
  void set_roots(System& s) {
    roots.clear();
    if (!opt.contact_events) return;
    const Particles& p = s.particles;
    for (const Pair& pr : s.neighbor_list().pairs())
      roots.push_back({std::size_t(p.id[pr.i]), std::size_t(p.id[pr.j]), p.radius[pr.i] + p.radius[pr.j]});
    check(CVodeRootInit(mem, int(roots.size()), roots.empty() ? nullptr : rootfn), "CVodeRootInit");
  }

  static void err(int, const char* module, const char* function, char* msg, void* data) {
    auto* im = static_cast<Impl*>(data);
    im->last_error = std::string(module ? module : "") + "/" + (function ? function : "") + ": " + (msg ? msg : "");
  }

  /// True when the System holds exactly the state this stepper wrote last.
  bool system_unchanged(const System& s) const {
    if (!ready || s.particles.size() != n || s.time != t) return false;
    const Particles& p = s.particles;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = std::size_t(p.id[k]);
      const Vec3 a = p.position[k], b = wrote_x[i], va = p.velocity[k], vb = wrote_v[i];
      if (a.x != b.x || a.y != b.y || a.z != b.z || va.x != vb.x || va.y != vb.y || va.z != vb.z) return false;
    }
    return true;
  }

  void check(int flag, const char* what) {
    if (flag < 0)
      throw std::runtime_error(std::string("CVODE setup: ") + what + " failed (flag " + std::to_string(flag) + ")");
  }

  void init(System& s) {
    const std::size_t nn = s.particles.size();
    if (nn == 0) throw std::invalid_argument("cvode: system has no particles");
    if (nn != n || !mem) {
      free_solver();
      n = nn;
      y = N_VNew_Serial(sunindextype(6 * n), ctx);
      atol = N_VNew_Serial(sunindextype(6 * n), ctx);
      if (!y || !atol) throw std::runtime_error("cvode: N_VNew_Serial failed");
    }
    const Particles& p = s.particles;
    xref.assign(n, Vec3{});
    double* yy = N_VGetArrayPointer(y);
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = std::size_t(p.id[k]);
      xref[i] = p.position[k];
      for (int c = 0; c < 3; ++c) {
        yy[3 * i + c] = 0.0;
        yy[3 * n + 3 * i + c] = p.velocity[k][c];
      }
    }
    L0 = s.box.lengths();
    rate = s.box.strain_rate();
    t0 = t = s.time;
    // tolerances: positions are displacements from xref, so rtol acts on what moved
    const double rmin = *std::min_element(p.radius.begin(), p.radius.end());
    const double ax = opt.atol_position > 0 ? opt.atol_position : 1e-3 * opt.rtol * rmin;
    const double av = opt.atol_velocity > 0 ? opt.atol_velocity : ax / s.min_contact_duration();
    double* at = N_VGetArrayPointer(atol);
    for (std::size_t j = 0; j < 3 * n; ++j) {
      at[j] = ax;
      at[3 * n + j] = av;
    }
    sys = &s;
    if (!mem) {
      mem = CVodeCreate(opt.method == "adams" ? CV_ADAMS : CV_BDF, ctx);
      if (!mem) throw std::runtime_error("cvode: CVodeCreate failed");
      steps_seen = rhs_seen = 0;
      check(CVodeSetErrHandlerFn(mem, err, this), "CVodeSetErrHandlerFn");
      check(CVodeInit(mem, rhs, t0, y), "CVodeInit");
      check(CVodeSetUserData(mem, this), "CVodeSetUserData");
      if (opt.method == "adams") {
        nls = SUNNonlinSol_FixedPoint(y, 0, ctx);
        if (!nls) throw std::runtime_error("cvode: SUNNonlinSol_FixedPoint failed");
        check(CVodeSetNonlinearSolver(mem, nls), "CVodeSetNonlinearSolver");
      } else {
        ls = SUNLinSol_SPGMR(y, SUN_PREC_NONE, 0, ctx);
        if (!ls) throw std::runtime_error("cvode: SUNLinSol_SPGMR failed");
        check(CVodeSetLinearSolver(mem, ls, nullptr), "CVodeSetLinearSolver");
      }
    } else {
      collect_stats();
      check(CVodeReInit(mem, t0, y), "CVodeReInit");
      steps_seen = rhs_seen = 0;  // ReInit resets CVODE's counters
    }
    check(CVodeSVtolerances(mem, opt.rtol, atol), "CVodeSVtolerances");
    check(CVodeSetMaxNumSteps(mem, opt.max_internal_steps), "CVodeSetMaxNumSteps");
    ready = true;
  }
};

CvodeStepper::CvodeStepper(CvodeOptions opt) : impl_(std::make_unique<Impl>(std::move(opt))) {}
CvodeStepper::~CvodeStepper() = default;

std::string CvodeStepper::name() const { return "cvode-" + impl_->opt.method; }

void CvodeStepper::reset() { impl_->ready = false; }

long CvodeStepper::internal_steps() const {
  impl_->collect_stats();
  return impl_->steps_base;
}
long CvodeStepper::contact_events() const { return impl_->events_total; }
long CvodeStepper::rhs_evaluations() const {
  impl_->collect_stats();
  return impl_->rhs_base;
}

void CvodeStepper::step(System& sys, double dt) {
  Impl& im = *impl_;
  if (!(dt > 0)) throw std::invalid_argument("cvode: dt must be > 0");
  sys.maintain();  // a due storage re-sort happens here; the state is read by id, so it is harmless
  const Vec3 r = sys.box.strain_rate();
  const bool fresh = !im.system_unchanged(sys) || r.x != im.rate.x || r.y != im.rate.y || r.z != im.rate.z;
  if (fresh) im.init(sys);
  im.sys = &sys;
  const double tout = im.t + dt;
  im.last_error.clear();
  // the neighbour list of the last force evaluation holds every pair that can touch soon
  if (im.opt.contact_events) {
    if (fresh) sys.compute_forces();  // else the list is current: step() ended with an evaluation
    im.set_roots(sys);
  }
  double tret = im.t;
  for (int events = 0;; ++events) {
    if (events > 100000) throw std::runtime_error("cvode: more than 1e5 contact events in one step (chattering?)");
    int flag = CVodeSetStopTime(im.mem, tout);
    if (flag < 0) throw std::runtime_error("cvode: CVodeSetStopTime failed");
    flag = CVode(im.mem, tout, im.y, &tret, CV_NORMAL);
    if (flag < 0) {
      im.ready = false;
      throw std::runtime_error("cvode: integration failed at t = " + std::to_string(tret) + " s (flag " +
                               std::to_string(flag) + (im.last_error.empty() ? "" : ": " + im.last_error) + ")");
    }
    if (flag != CV_ROOT_RETURN || tret >= tout) break;
    // a contact started or ended: the force is discontinuous there (dashpot) or has a kink
    // (spring), so restart the multistep history exactly at the event
    ++im.events_total;
    im.collect_stats();
    im.check(CVodeReInit(im.mem, tret, im.y), "CVodeReInit");
    im.steps_seen = im.rhs_seen = 0;
  }
  // the returned state, made consistent in the System (forces and stats of this very state)
  im.scatter(tout, N_VGetArrayPointer(im.y));
  sys.compute_forces();
  sys.time = tout;
  ++sys.step;
  im.t = tout;
  const Particles& p = sys.particles;
  im.wrote_x.resize(im.n);
  im.wrote_v.resize(im.n);
  for (std::size_t k = 0; k < im.n; ++k) {
    const std::size_t i = std::size_t(p.id[k]);
    im.wrote_x[i] = p.position[k];
    im.wrote_v[i] = p.velocity[k];
  }
}

std::unique_ptr<Stepper> make_sundials_stepper(const std::string& name, CvodeOptions opt) {
  if (name == "cvode" || name == "cvode-adams") {
    opt.method = "adams";
    return std::make_unique<CvodeStepper>(std::move(opt));
  }
  if (name == "cvode-bdf") {
    opt.method = "bdf";
    return std::make_unique<CvodeStepper>(std::move(opt));
  }
  throw std::invalid_argument("unknown SUNDIALS stepper '" + name + "' (expected cvode, cvode-adams or cvode-bdf)");
}

}  // namespace granmix
