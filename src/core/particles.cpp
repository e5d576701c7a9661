#include "granmix/particles.hpp"

namespace granmix {
namespace {
template <class T>
void apply(std::vector<T>& v, const std::vector<std::uint32_t>& perm) {
  std::vector<T> out(v.size());
  for (std::size_t s = 0; s < perm.size(); ++s) out[s] = v[perm[s]];
  v.swap(out);
}
}  // namespace

void Particles::permute(const std::vector<std::uint32_t>& perm) {
  apply(position, perm); apply(velocity, perm); apply(force, perm);
  apply(radius, perm); apply(inv_mass, perm); apply(species, perm); apply(id, perm);
  if (rotates()) { apply(omega, perm); apply(torque, perm); }
}

}  // namespace granmix
