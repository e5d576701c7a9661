// The snapshot contract checked on the data themselves (docs/format.md, "Snapshot file",
// version 1): what every reader and writer of a Snapshot relies on. The messages name the
// field as the HDF5 file stores it.
#include <cmath>
#include <stdexcept>
#include <string>

#include "granmix/snapshot.hpp"

namespace granmix {

void Snapshot::validate() const {
  const std::size_t n = position.size();
  if (radius.size() != n)
    throw std::invalid_argument("/particles/radius has " + std::to_string(radius.size()) + " entries, /particles/position " + std::to_string(n));
  if (species.size() != n)
    throw std::invalid_argument("/particles/species has " + std::to_string(species.size()) + " entries, /particles/position " + std::to_string(n));
  if (!velocity.empty() && velocity.size() != n)
    throw std::invalid_argument("/particles/velocity has " + std::to_string(velocity.size()) + " rows, /particles/position " + std::to_string(n));
  const Vec3& L = box.lengths();
  for (int k = 0; k < 3; ++k)
    if (!(L[k] > 0) || !std::isfinite(L[k])) throw std::invalid_argument("/box lengths must be finite and > 0");
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& p = position[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw std::invalid_argument("/particles/position has a non-finite value (particle " + std::to_string(i) + ")");
    if (!(radius[i] > 0) || !std::isfinite(radius[i]))
      throw std::invalid_argument("/particles/radius must be finite and > 0 (particle " + std::to_string(i) + ")");
    if (species[i] != 0 && species[i] != 1)
      throw std::invalid_argument("/particles/species must be 0 (A) or 1 (B) (particle " + std::to_string(i) + ")");
    if (!velocity.empty()) {
      const Vec3& v = velocity[i];
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
        throw std::invalid_argument("/particles/velocity has a non-finite value (particle " + std::to_string(i) + ")");
    }
  }
  auto finite = [](const Vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); };
  if (!angular_velocity.empty() && angular_velocity.size() != n)
    throw std::invalid_argument("/granmix/rotation/angular_velocity has " + std::to_string(angular_velocity.size()) +
                                " rows, /particles/position " + std::to_string(n));
  for (std::size_t i = 0; i < angular_velocity.size(); ++i)
    if (!finite(angular_velocity[i]))
      throw std::invalid_argument("/granmix/rotation/angular_velocity has a non-finite value (particle " + std::to_string(i) + ")");
  for (const ContactRecord& c : contacts) {
    if (!(c.i >= 0 && c.i < c.j && c.j < std::int64_t(n)))
      throw std::invalid_argument("/granmix/contacts/pair (" + std::to_string(c.i) + ", " + std::to_string(c.j) +
                                  ") is not two particle indices i < j < " + std::to_string(n));
    if (!finite(c.xi)) throw std::invalid_argument("/granmix/contacts/spring has a non-finite value");
  }
  try {
    material.validate();
  } catch (const std::exception& e) {
    throw std::invalid_argument(std::string("/material: ") + e.what());
  }
}

}  // namespace granmix
