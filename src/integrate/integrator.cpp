// Time steppers (include/granmix/integrator.hpp): velocity Verlet with the velocity predictor
// and the fused integration pass, and the stepper registry.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <type_traits>

#include "granmix/integrator.hpp"
#include "granmix/parallel_for.hpp"

namespace granmix {

// Kick-drift-kick with a velocity predictor for the velocity-dependent forces: the dashpot
// and the background damping are evaluated with v(t+dt) ~ v(t+dt/2) + (dt/2) a(t) instead of
// the half-step velocity. Using v(t+dt/2), as plain velocity Verlet (and LAMMPS' fix nve)
// does, makes the damping first order in dt; the predictor restores second order for the
// restitution coefficient (tests/integrate/test_collision.cpp) at the cost of one scratch
// array. Positions stay exactly those of velocity Verlet.
void VelocityVerlet::advance(System& sys, double dt, bool leave_kick) {
  Particles& p = sys.particles;
  if (sys.maintain()) {
    // storage was re-sorted (forces permuted with it); nothing of ours is live here
  }
  if (!have_forces_) {
    sys.compute_forces();
    have_forces_ = true;
  }
  const std::size_t n = p.size();
  vpred_.resize(n);
  const Vec3 rate = sys.box.strain_rate();
  const bool deform = rate.x != 0 || rate.y != 0 || rate.z != 0;
  const Vec3 s = deform ? Vec3{std::exp(rate.x * dt), std::exp(rate.y * dt), std::exp(rate.z * dt)} : Vec3{1, 1, 1};
  if (deform) sys.box.set_lengths(cmul(sys.box.lengths(), s));
  Vec3* x = p.position.data();
  Vec3* v = p.velocity.data();
  Vec3* f = p.force.data();
  const double* im = p.inv_mass.data();
  Vec3* vp = vpred_.data();
  const double h = 0.5 * dt;
  const double gb = sys.material.background_viscosity;
  // One pass: first half kick and drift; v keeps v(t+dt/2), vp the predicted v(t+dt), and the
  // force array is set to the background damping at vp (what compute_forces() would set), so
  // that the force evaluation below only adds the contacts. Fusing the passes saves two streams
  // over the particle arrays, which large (out-of-cache) systems pay for. Written in scalar
  // components: with Vec3 temporaries GCC 12 spilled them to the stack and reloaded them as
  // one 16-byte vector, a store-forwarding stall that made this loop 65% of a W2 step.
  // A pending final kick of the previous step (step_and_continue) is applied first, in the
  // same pass, with that step's dt/2: v(t) = v(t-dt/2) + (dt_prev/2) a(t), exactly as its own
  // pass would have.
  const double hp = pending_h_;
  const bool pending = kick_pending_;
  const int threads = sys.step_threads();  // per particle: the same result on any number
  auto drift = [&](auto deform_tag, auto pending_tag) {
    constexpr bool kDeform = decltype(deform_tag)::value;
    constexpr bool kPending = decltype(pending_tag)::value;
    return parallel_max(n, threads, [&](std::size_t i0, std::size_t i1) {
    double vmax2 = 0.0;
    for (std::size_t i = i0; i < i1; ++i) {
      double ux = v[i].x, uy = v[i].y, uz = v[i].z;
      if constexpr (kPending) {
        const double b = hp * im[i];
        ux += b * f[i].x, uy += b * f[i].y, uz += b * f[i].z;
      }
      const double a = h * im[i];
      const double kx = a * f[i].x, ky = a * f[i].y, kz = a * f[i].z;
      const double vx = ux + kx, vy = uy + ky, vz = uz + kz;
      vmax2 = std::max(vmax2, vx * vx + vy * vy + vz * vz);
      double px = x[i].x + dt * vx, py = x[i].y + dt * vy, pz = x[i].z + dt * vz;
      if constexpr (kDeform) {  // affine remap (positions are wrapped at list rebuilds)
        px *= s.x;
        py *= s.y;
        pz *= s.z;
      }
      x[i].x = px, x[i].y = py, x[i].z = pz;
      v[i].x = vx, v[i].y = vy, v[i].z = vz;
      const double wx = vx + kx, wy = vy + ky, wz = vz + kz;  // predicted v(t+dt)
      vp[i].x = wx, vp[i].y = wy, vp[i].z = wz;
      f[i].x = -gb * wx, f[i].y = -gb * wy, f[i].z = -gb * wz;
    }
    return vmax2;
    });
  };
  const double vmax2 = deform ? (kick_pending_ ? drift(std::true_type{}, std::true_type{})
                                              : drift(std::true_type{}, std::false_type{}))
                              : (kick_pending_ ? drift(std::false_type{}, std::true_type{})
                                               : drift(std::false_type{}, std::false_type{}));
  kick_pending_ = false;
  if (p.rotates()) {
    // rotation (frictional systems): the same kick, with the torques and I = (2/5) m r^2; no
    // background damping acts on it (the torque array starts at zero, the contacts add theirs)
    wpred_.resize(n);
    Vec3* w = p.omega.data();
    Vec3* tq = p.torque.data();
    Vec3* wp = wpred_.data();
    parallel_for(n, threads, [&](std::size_t i0, std::size_t i1) {
      for (std::size_t i = i0; i < i1; ++i) {
        const double ii = p.inv_inertia(i);
        Vec3 u = w[i];
        if (pending) u += (hp * ii) * tq[i];
        const Vec3 k = (h * ii) * tq[i];
        w[i] = u + k;
        wp[i] = w[i] + k;
        tq[i] = Vec3{};
      }
    });
  }
  // every particle moved by dt |v_half| (peculiar; the affine part the list handles itself):
  // tell the list, so it can skip its displacement check while that cannot matter
  sys.neighbor_list().report_motion_bound(dt * std::sqrt(vmax2) * (deform ? std::max({s.x, s.y, s.z}) : 1.0));
  if (p.rotates()) {
    // springs advance with the motion of the step (v(t+dt/2), w(t+dt/2)); dashpots see vp, wp
    sys.add_frictional_contact_forces(vp, wpred_.data(), v, p.omega.data(), dt);
  } else {
    sys.add_contact_forces(vp);
  }
  kick_pending_ = true;
  pending_h_ = h;
  if (!leave_kick) sync(sys);
  sys.time += dt;
  ++sys.step;
}

void VelocityVerlet::sync(System& sys) {
  if (!kick_pending_) return;
  Particles& p = sys.particles;
  Vec3* v = p.velocity.data();
  const Vec3* f = p.force.data();
  const double* im = p.inv_mass.data();
  const double h = pending_h_;
  const std::size_t n = p.size();
  const int threads = sys.step_threads();
  parallel_for(n, threads, [&](std::size_t i0, std::size_t i1) {
    for (std::size_t i = i0; i < i1; ++i) {
      const double a = h * im[i];
      v[i].x += a * f[i].x, v[i].y += a * f[i].y, v[i].z += a * f[i].z;
    }
  });
  if (p.rotates()) {
    Vec3* w = p.omega.data();
    const Vec3* tq = p.torque.data();
    parallel_for(n, threads, [&](std::size_t i0, std::size_t i1) {
      for (std::size_t i = i0; i < i1; ++i) w[i] += (h * p.inv_inertia(i)) * tq[i];
    });
  }
  kick_pending_ = false;
}

void VelocityVerlet::reset() {
  if (kick_pending_) throw std::logic_error("velocity-verlet: reset() with a half kick pending (call sync() first)");
  have_forces_ = false;
}

std::unique_ptr<Stepper> make_stepper(const std::string& name) {
  if (name == "velocity-verlet" || name == "verlet") return std::make_unique<VelocityVerlet>();
  throw std::invalid_argument("unknown integrator '" + name + "' (expected velocity-verlet)");
}

}  // namespace granmix
