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
/// Sets gamma = gamma_b = 0 and a zero strain rate for the lifetime of the guard.
class ElasticOnly {
 public:
  explicit ElasticOnly(System& s) : s_(s), m_(s.material), rate_(s.box.strain_rate()) {
    s_.material.viscosity = 0.0;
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

/// <|f_c|> = k <delta> over the pairs of the neighbour list that overlap.
std::pair<double, std::size_t> mean_contact_force(System& sys) {
  double s = 0.0;
  std::size_t c = 0;
  for_each_overlap(sys, [&](const Overlap& o) {
    s += o.overlap;
    ++c;
  });
  return {c ? sys.material.stiffness * s / double(c) : 0.0, c};
}
}  // namespace

ForceResidual elastic_force_residual(System& sys) {
  ElasticOnly guard(sys);
  sys.compute_forces();
  ForceResidual r;
  r.max_force = max_force(sys);
  std::tie(r.mean_force, r.contacts) = mean_contact_force(sys);
  return r;
}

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
                     : opt.uniform_mass ? sys.material.contact_duration(0.5 * m_max) / 50.0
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
  double fmean = mean_contact_force(sys).first;
  std::int64_t step = 0;
  for (;; ++step) {
    // convergence check on the forces of the current positions
    const double fmax = max_force(sys);
    if (step % std::max(1, opt.mean_force_every) == 0) fmean = mean_contact_force(sys).first;
    double resid = fmean > 0 ? fmax / fmean : (fmax > 0 ? INFINITY : 0.0);
    if (resid < opt.residual_tol) {  // confirm with a fresh mean force
      fmean = mean_contact_force(sys).first;
      resid = fmean > 0 ? fmax / fmean : (fmax > 0 ? INFINITY : 0.0);
    }
    if (opt.observer && opt.observe_every > 0 && step % opt.observe_every == 0) opt.observer(step, resid);
    res.residual = resid;
    res.max_force = fmax;
    res.mean_force = fmean;
    if (!(fmean > opt.unjammed_overlap * r_min * sys.material.stiffness)) {
      res.unjammed = true;  // <delta> = <|f_c|> / k below the floor, or no contact at all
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
                          (fmean / sys.material.stiffness);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace granmix
