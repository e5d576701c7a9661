// FIRE (Bitzek et al. 2006) with the paper's parameters; semi-implicit Euler MD part.
#include "granmix/fire.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>

#include "granmix/overlaps.hpp"

namespace granmix {

namespace {
/// Switches every dashpot off (the contact law's, gamma_b) and sets a zero strain rate for the
/// lifetime of the guard.
class ElasticOnly {
 public:
  explicit ElasticOnly(System& s) : s_(s), m_(s.material), rate_(s.box.strain_rate()) {
    s_.material.viscosity = 0.0;          // linear law
    s_.material.hertz_restitution = 1.0;  // Hertz law
    s_.material.background_viscosity = 0.0;
    s_.box.set_strain_rate({0, 0, 0});
  }
  ~ElasticOnly() {
    s_.material = m_;
    s_.box.set_strain_rate(rate_);
  }
  ElasticOnly(const ElasticOnly&) = delete;
  ElasticOnly& operator=(const ElasticOnly&) = delete;

 private:
  System& s_;
  Material m_;
  Vec3 rate_;
};

double max_force(const System& sys) {
  double m2 = 0.0;
  for (const auto& f : sys.particles.force) m2 = std::max(m2, norm2(f));
  return std::sqrt(m2);
}

/// Mean elastic contact force <|f_c|> and mean overlap <delta> over the pairs of the
/// neighbour list that overlap, and their count.
struct ContactMeans {
  double force = 0.0, overlap = 0.0;
  std::size_t count = 0;
};
ContactMeans contact_means(System& sys) {
  ContactMeans m;
  with_law(sys.contact_law(), [&](const auto& law) {
    for_each_overlap(sys, [&](const Overlap& o) {
      m.force += law.elastic_force(o.overlap, o.r_eff);
      m.overlap += o.overlap;
      ++m.count;
    });
  });
  if (m.count) {
    // the linear law: k sum(delta) / count, as before the law became an interface (same rounding)
    if (const auto* lin = std::get_if<LinearSpringDashpot>(&sys.contact_law())) m.force = lin->elastic_force(m.overlap);
    m.force /= double(m.count);
    m.overlap /= double(m.count);
  }
  return m;
}
}  // namespace

ForceResidual elastic_force_residual(System& sys) {
  ElasticOnly guard(sys);
  sys.compute_forces();
  ForceResidual r;
  r.max_force = max_force(sys);
  const ContactMeans m = contact_means(sys);
  r.mean_force = m.force;
  r.contacts = m.count;
  return r;
}

namespace {
/// The shortest collision with every mass m: two of the largest spheres (the stiffest geometry).
double uniform_mass_duration(const System& sys, double m) {
  const auto& r = sys.particles.radius;
  const double r_max = r.empty() ? 0.0 : *std::max_element(r.begin(), r.end());
  return with_law(sys.contact_law(), [&](const auto& l) { return l.contact_duration(0.5 * m, 0.5 * r_max, r_max); });
}
}  // namespace

FireResult fire_relax(System& sys, const FireOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(opt.residual_tol > 0)) throw std::invalid_argument("fire: residual_tol must be > 0");
  ElasticOnly guard(sys);
  Particles& p = sys.particles;
  const std::size_t n = p.size();
  // The minimum does not depend on the masses: with uniform_mass every particle gets the mass
  // of the heaviest one, so the stable step is that of the coarse particles (fines no longer
  // limit it), and dt0 follows from that mass.
  double m_max = 0.0;
  for (double im : p.inv_mass) m_max = std::max(m_max, 1.0 / im);
  const double dt0 = opt.dt0 > 0 ? opt.dt0
                     : opt.uniform_mass ? uniform_mass_duration(sys, m_max) / 50.0
                                        : sys.default_time_step();
  const double uniform_im = 1.0 / m_max;
  const double r_min = n ? *std::min_element(p.radius.begin(), p.radius.end()) : 0.0;
  const double dt_max = opt.dt_max_factor * dt0;
  double dt = dt0;
  double alpha = opt.alpha_start;
  int n_pos = 0;
  FireResult res;
  for (auto& v : p.velocity) v = {};
  sys.compute_forces();
  ContactMeans means = contact_means(sys);
  double fmean = means.force;
  std::int64_t step = 0;
  for (;; ++step) {
    // convergence check on the forces of the current positions
    const double fmax = max_force(sys);
    if (step % std::max(1, opt.mean_force_every) == 0) fmean = (means = contact_means(sys)).force;
    double resid = fmean > 0 ? fmax / fmean : (fmax > 0 ? INFINITY : 0.0);
    if (resid < opt.residual_tol) {  // confirm with a fresh mean force
      fmean = (means = contact_means(sys)).force;
      resid = fmean > 0 ? fmax / fmean : (fmax > 0 ? INFINITY : 0.0);
    }
    if (opt.observer && opt.observe_every > 0 && step % opt.observe_every == 0) opt.observer(step, resid);
    res.residual = resid;
    res.max_force = fmax;
    res.mean_force = fmean;
    if (!(means.overlap > opt.unjammed_overlap * r_min)) {
      res.unjammed = true;  // <delta> below the floor, or no contact at all
      break;
    }
    if (resid < opt.residual_tol) {
      res.converged = true;
      break;
    }
    if (!std::isfinite(fmax)) throw std::runtime_error("fire: non-finite force (overlaps exploded?)");
    if (step >= opt.max_steps) break;

    // storage may be re-sorted here (all arrays, FIRE's velocities and forces included)
    sys.maintain();
    Vec3* v = p.velocity.data();
    const Vec3* f = p.force.data();
    const double* im = p.inv_mass.data();
    // power P = F . v decides between acceleration and restart
    double P = 0.0;
    for (std::size_t i = 0; i < n; ++i) P += dot(f[i], v[i]);
    if (P > 0) {
      if (++n_pos > opt.n_min) {
        dt = std::min(dt * opt.f_inc, dt_max);
        alpha *= opt.f_alpha;
      }
    } else {
      n_pos = 0;
      dt *= opt.f_dec;
      alpha = opt.alpha_start;
      for (std::size_t i = 0; i < n; ++i) v[i] = {};
      ++res.restarts;
    }
    // MD part (semi-implicit Euler), then the FIRE velocity mixing v <- (1-a) v + a |v| F^
    double v2 = 0.0, f2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      v[i] += (dt * (opt.uniform_mass ? uniform_im : im[i])) * f[i];
      v2 += norm2(v[i]);
      f2 += norm2(f[i]);
    }
    const double mix = f2 > 0 ? alpha * std::sqrt(v2 / f2) : 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      v[i] = (1.0 - alpha) * v[i] + mix * f[i];
      p.position[i] += dt * v[i];  // no wrap: the neighbour list wraps at rebuilds
    }
    sys.compute_forces();
  }
  for (auto& v : p.velocity) v = {};
  res.steps = step;
  res.potential = sys.stats().potential;
  res.final_dt = dt;
  if (fmean > 0)
    res.precision_floor = std::numeric_limits<double>::epsilon() *
                          std::max({sys.box.lengths().x, sys.box.lengths().y, sys.box.lengths().z}) /
                          means.overlap;
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace granmix
