// Protocol stages of the Driver (include/granmix/protocol.hpp): run, deform_to, relax, the
// stability check, and the static residual and pressure by contact type.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "granmix/overlaps.hpp"
#include "granmix/protocol.hpp"
#include "granmix/rattlers.hpp"
#include "granmix/number_text.hpp"

namespace granmix {

StaticResidual static_residual(System& sys) {
  sys.neighbor_list().update(sys.box, sys.particles);
  const std::size_t n = sys.particles.size();
  std::vector<Overlap> ov;
  std::vector<Contact> contacts;
  for_each_overlap(sys, [&](const Overlap& o) {
    ov.push_back(o);
    contacts.push_back({o.i, o.j, o.overlap});
  });
  // a frictional packing holds particles with 2 or 3 contacts too (the tangential forces balance
  // them): its rattlers are those with fewer than 2
  const bool frictional = sys.frictional();
  const auto keep = non_rattler_mask(n, contacts, frictional ? 2 : 4);
  std::vector<Vec3> f(n);
  double fsum = 0.0;
  std::size_t nc = 0;
  with_law(sys.contact_law(), [&](const auto& law) {
    for (const auto& o : ov) {
      if (!keep[o.i] || !keep[o.j]) continue;
      const double fn = law.elastic_force(o.overlap, o.r_eff);
      if (!frictional) {  // a frictional system's balance is its own total force (below)
        const Vec3 F = (fn / o.l) * o.d;
        f[o.i] += F;
        f[o.j] -= F;
      }
      fsum += fn;
      ++nc;
    }
  });
  StaticResidual r;
  r.contacts = nc;
  r.mean_contact_force = nc ? fsum / double(nc) : 0.0;
  double fmax = 0.0;
  if (frictional) {
    // balance of the normal and the tangential contact forces and of their torques: the System's
    // own force and torque of its last evaluation (dashpots and drag vanish at rest), the torque
    // over the radius as a force; the normal forces alone do not balance a frictional packing
    const auto& P = sys.particles;
    for (std::size_t i = 0; i < n; ++i)
      if (keep[i]) {
        ++r.non_rattlers;
        fmax = std::max({fmax, norm(P.force[i]), norm(P.torque[i]) / P.radius[i]});
      }
    r.max_force_ratio = r.mean_contact_force > 0 ? fmax / r.mean_contact_force : 0.0;
    return r;
  }
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i]) { ++r.non_rattlers; fmax = std::max(fmax, norm(f[i])); }
  r.max_force_ratio = r.mean_contact_force > 0 ? fmax / r.mean_contact_force : 0.0;
  return r;
}

std::array<double, 3> elastic_pressure_by_type(System& sys) {
  sys.neighbor_list().update(sys.box, sys.particles);
  const auto& sp = sys.particles.species;
  std::array<double, 3> w{0, 0, 0};
  with_law(sys.contact_law(), [&](const auto& law) {
    for_each_overlap(sys, [&](const Overlap& o) {
      w[contact_type(sp[o.i], sp[o.j])] += law.elastic_force(o.overlap, o.r_eff) * o.l;
    });
  });
  const double s = 1.0 / (3.0 * sys.box.volume());
  for (auto& x : w) x *= s;
  return w;
}

Driver::Driver(System& sys, double dt, double sample_every, std::unique_ptr<Stepper> stepper)
    : sys_(sys), dt_(dt), sample_every_(sample_every), stepper_(stepper ? std::move(stepper) : make_stepper("velocity-verlet")) {
  if (!(dt > 0) || !std::isfinite(dt)) throw std::invalid_argument("driver: time step must be > 0");
  next_sample_ = sys_.time;
  last_good_ = sys_.snapshot();
}

void Driver::check_and_sample(const std::string& stage, double fraction) {
  const double ke = sys_.kinetic_energy();
  const ForceStats& st = sys_.stats();
  std::string cause, cure;
  const double lim = with_law(sys_.contact_law(), [](const auto& l) { return l.max_overlap_ratio(); });
  // a frictional system: the rotational energy too (its tangential springs are in the potential)
  if (!std::isfinite(ke) || !std::isfinite(st.potential) || (sys_.frictional() && !std::isfinite(sys_.rotational_energy()))) {
    cause = "non-finite energy";
  } else if (st.max_overlap_ratio > lim) {
    cause = "an overlap of " + gtext(st.max_overlap_ratio) + " of the smaller radius";
    // the Hertz law's time step is that of a contact at its overlap bound: beyond it, raise the
    // bound (dt follows); the linear law's bound is a sign of a too large dt
    if (sys_.material.law == HertzTsuji::name)
      cure = " beyond material.hertz_max_overlap = " + gtext(lim) +
             ", for which dt was chosen: raise material.hertz_max_overlap (dt follows) or lower the density";
  }
  if (!cause.empty()) {
    std::ostringstream os;
    os << "unstable dynamics in stage '" << stage << "' at t = " << sys_.time << " s (step " << sys_.step
       << "): " << cause;
    if (!cure.empty())
      os << cure;
    else
      os << "; the time step dt = " << dt_ << " s is too large for this state: try dt <= " << 0.5 * dt_
         << " s (protocol.dt_fraction halved)";
    throw InstabilityError(os.str(), 0.5 * dt_, last_good_);
  }
  last_good_ = sys_.snapshot();
  for (auto* o : observers_) o->sample(sys_, stage, fraction);
}

void Driver::advance(const std::string& stage, double fraction, bool more) {
  const bool sampling = sys_.time + dt_ >= next_sample_;
  if (sampling) sys_.request_stats();  // measured in the pair loop of this step
  // between steps that nobody looks at, the stepper may keep its last half kick for the next
  if (more && !sampling) stepper_->step_and_continue(sys_, dt_);
  else stepper_->step(sys_, dt_);
  ++steps_;
  if (sys_.time >= next_sample_) {
    stepper_->sync(sys_);
    next_sample_ = sys_.time + sample_every_;
    check_and_sample(stage, fraction);
  }
}

void Driver::run(double duration, const std::string& stage) {
  sys_.stage = stage;
  sys_.box.set_isotropic_strain_rate(0.0);
  const std::int64_t n = std::int64_t(std::llround(duration / dt_));
  for (std::int64_t k = 0; k < n; ++k) advance(stage, double(k + 1) / double(n), k + 1 < n);
}

void Driver::strain(const Vec3& rate, double duration, const std::string& stage) {
  sys_.stage = stage;
  const std::int64_t n = std::int64_t(std::llround(duration / dt_));
  sys_.box.set_strain_rate(rate);
  for (std::int64_t k = 0; k < n; ++k) advance(stage, double(k + 1) / double(n), k + 1 < n);
  sys_.box.set_isotropic_strain_rate(0.0);
  stepper_->reset();
}

void Driver::deform_to(double nu_target, double rate_v, const std::string& stage) {
  sys_.stage = stage;
  if (!(rate_v > 0)) throw std::invalid_argument("deform_to: rate must be > 0");
  const double vs = sys_.solid_volume();
  const double nu_start = sys_.volume_fraction();
  const double total = std::log(nu_target / nu_start);
  if (total == 0) return;
  const double sign = total > 0 ? -1.0 : 1.0;  // compress (box shrinks) to raise nu
  const double per_axis = sign * rate_v / 3.0;
  // d ln V = 3 per_axis dt per step; remaining ln(V_target / V)
  while (true) {
    const double remaining = std::log(vs / nu_target / sys_.box.volume());  // ln(V_t / V)
    const double step_lnv = 3.0 * per_axis * dt_;
    if (std::abs(remaining) <= std::abs(step_lnv)) {
      sys_.box.set_isotropic_strain_rate(remaining / (3.0 * dt_));
      advance(stage, 1.0, false);
      break;
    }
    sys_.box.set_isotropic_strain_rate(per_axis);
    advance(stage, std::log(sys_.volume_fraction() / nu_start) / total, true);
  }
  sys_.box.set_isotropic_strain_rate(0.0);
  // land exactly on the target despite rounding of the exponentials
  const double s = std::cbrt(sys_.solid_volume() / nu_target / sys_.box.volume());
  sys_.scale_box({s, s, s});
  stepper_->reset();
}

RelaxResult Driver::relax_damped(const RelaxCriteria& c, const std::string& stage) {
  sys_.stage = stage;
  sys_.box.set_isotropic_strain_rate(0.0);
  RelaxResult r;
  r.method = "damped";
  const double t0 = sys_.time;
  const std::int64_t s0 = steps_;
  const std::int64_t every = std::max<std::int64_t>(1, std::llround(c.check_every / dt_));
  while (true) {
    for (std::int64_t k = 0; k < every; ++k)
      advance(stage, std::min(1.0, (sys_.time - t0) / c.max_time), k + 1 < every);
    const double elapsed = sys_.time - t0;
    if (elapsed < c.min_time) continue;
    const double pe = sys_.stats().potential;
    r.ke_ratio = pe > 0 ? sys_.kinetic_energy() / pe : INFINITY;
    if (r.ke_ratio < c.ke_ratio) {
      r.force_ratio = static_residual(sys_).max_force_ratio;
      if (r.force_ratio < c.force_tol) { r.converged = true; break; }
    }
    if (elapsed >= c.max_time) {
      r.force_ratio = static_residual(sys_).max_force_ratio;
      break;
    }
  }
  r.time = sys_.time - t0;
  r.steps = steps_ - s0;
  return r;
}

}  // namespace granmix
