#include <cmath>
#include <stdexcept>

#include "granmix/integrator.hpp"

namespace granmix {

void VelocityVerlet::step(System& sys, double dt) {
  Particles& p = sys.particles;
  if (!have_forces_) {
    sys.compute_forces();
    have_forces_ = true;
  }
  const std::size_t n = p.size();
  const Vec3 rate = sys.box.strain_rate();
  const bool deform = rate.x != 0 || rate.y != 0 || rate.z != 0;
  const Vec3 s = deform ? Vec3{std::exp(rate.x * dt), std::exp(rate.y * dt), std::exp(rate.z * dt)} : Vec3{1, 1, 1};
  if (deform) sys.box.set_lengths(cmul(sys.box.lengths(), s));
  const Vec3 L = sys.box.lengths();
  Vec3* x = p.position.data();
  Vec3* v = p.velocity.data();
  const Vec3* f = p.force.data();
  const double* im = p.inv_mass.data();
  const double h = 0.5 * dt;
  for (std::size_t i = 0; i < n; ++i) {
    v[i] += (h * im[i]) * f[i];
    Vec3 xi = x[i] + dt * v[i];
    if (deform) xi = cmul(xi, s);
    // positions move far less than a box edge per step: one conditional wrap suffices
    for (int k = 0; k < 3; ++k) {
      if (xi[k] >= L[k]) xi[k] -= L[k];
      else if (xi[k] < 0) xi[k] += L[k];
      if (!(xi[k] >= 0 && xi[k] < L[k])) xi = sys.box.wrap(xi);  // NaN or a jump: full wrap
    }
    x[i] = xi;
  }
  sys.compute_forces();  // may re-sort storage: fetch the arrays again
  v = p.velocity.data();
  f = p.force.data();
  im = p.inv_mass.data();
  for (std::size_t i = 0; i < n; ++i) v[i] += (h * im[i]) * f[i];
  sys.time += dt;
  ++sys.step;
}

std::unique_ptr<Stepper> make_stepper(const std::string& name) {
  if (name == "velocity-verlet" || name == "verlet") return std::make_unique<VelocityVerlet>();
  throw std::invalid_argument("unknown integrator '" + name + "' (expected velocity-verlet)");
}

}  // namespace granmix
