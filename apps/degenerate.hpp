// Checks on a packing that the commands computing mechanics from a snapshot share: two
// particles whose centres coincide have no contact normal, so forces, K and the certificate
// are undefined there (not zero). A clear error instead of K = 0 "ok" or NaN dynamics.
#pragma once
#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "granmix/detector.hpp"
#include "granmix/snapshot.hpp"

namespace granmix::cli {

/// Throws naming the first pair (and the count) of particles whose centres are closer than
/// 1e-9 of the smaller radius (minimum image). Returns the contacts (overlapping pairs).
inline std::vector<Contact> require_distinct_centres(const Snapshot& s, const std::string& file, const std::string& what) {
  auto det = make_detector("hgrid");
  const auto contacts = find_contacts(*det, s.box, s.position, s.radius);
  std::size_t n = 0;
  const Contact* first = nullptr;
  double dfirst = 0;
  for (const auto& c : contacts) {
    const double d = s.radius[c.i] + s.radius[c.j] - c.overlap;  // centre distance
    if (d < 1e-9 * std::min(s.radius[c.i], s.radius[c.j])) {
      if (!first) first = &c, dfirst = d;
      ++n;
    }
  }
  if (!first) return contacts;
  std::ostringstream os;
  os << file << ": degenerate packing: particles " << first->i << " and " << first->j
     << " have coinciding centres (distance " << dfirst << " m";
  if (n > 1) os << "; " << n << " such pairs in all";
  os << "): their contact has no normal direction, so " << what << " cannot be computed";
  throw std::runtime_error(os.str());
}

}  // namespace granmix::cli
