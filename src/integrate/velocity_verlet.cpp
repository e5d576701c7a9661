#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "granmix/integrator.hpp"

namespace granmix {

// Kick-drift-kick with a velocity predictor for the velocity-dependent forces: the dashpot
// and the background damping are evaluated with v(t+dt) ~ v(t+dt/2) + (dt/2) a(t) instead of
// the half-step velocity. Using v(t+dt/2), as plain velocity Verlet (and LAMMPS' fix nve)
// does, makes the damping first order in dt; the predictor restores second order for the
// restitution coefficient (tests/integrate/test_collision.cpp) at the cost of one scratch
// array. Positions stay exactly those of velocity Verlet.
void VelocityVerlet::step(System& sys, double dt) {
  Particles& p = sys.particles;
  if (sys.maintain()) {
    // storage was re-sorted (forces permuted with it); nothing of ours is live here
  }
  if (!have_forces_) {
    sys.compute_forces();
    have_forces_ = true;
  }
  const std::size_t n = p.size();
  vhalf_.resize(n);
  const Vec3 rate = sys.box.strain_rate();
  const bool deform = rate.x != 0 || rate.y != 0 || rate.z != 0;
  const Vec3 s = deform ? Vec3{std::exp(rate.x * dt), std::exp(rate.y * dt), std::exp(rate.z * dt)} : Vec3{1, 1, 1};
  if (deform) sys.box.set_lengths(cmul(sys.box.lengths(), s));
  Vec3* x = p.position.data();
  Vec3* v = p.velocity.data();
  const Vec3* f = p.force.data();
  const double* im = p.inv_mass.data();
  Vec3* vh = vhalf_.data();
  const double h = 0.5 * dt;
  double vmax2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 kick = (h * im[i]) * f[i];
    const Vec3 vhi = v[i] + kick;
    vmax2 = std::max(vmax2, norm2(vhi));
    Vec3 xi = x[i] + dt * vhi;
    if (deform) xi = cmul(xi, s);  // affine remap (positions are wrapped at list rebuilds)
    x[i] = xi;
    vh[i] = vhi;
    v[i] = vhi + kick;  // predicted v(t+dt) for the dashpot and background damping
  }
  // every particle moved by dt |v_half| (peculiar; the affine part the list handles itself):
  // tell the list, so it can skip its displacement check while that cannot matter
  sys.neighbor_list().report_motion_bound(dt * std::sqrt(vmax2) * (deform ? std::max({s.x, s.y, s.z}) : 1.0));
  sys.compute_forces();
  for (std::size_t i = 0; i < n; ++i) v[i] = vh[i] + (h * im[i]) * f[i];
  sys.time += dt;
  ++sys.step;
}

std::unique_ptr<Stepper> make_stepper(const std::string& name) {
  if (name == "velocity-verlet" || name == "verlet") return std::make_unique<VelocityVerlet>();
  throw std::invalid_argument("unknown integrator '" + name + "' (expected velocity-verlet)");
}

}  // namespace granmix
