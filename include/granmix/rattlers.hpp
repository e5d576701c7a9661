// Iterative rattler removal (paper section "Mechanically stable system"; docs/analysis.md).
#pragma once
#include <cstdint>
#include <span>
#include <vector>

#include "granmix/detector.hpp"

namespace granmix {

/// Repeatedly removes particles with fewer than `min_contacts` contacts (counting only contacts
/// with other remaining particles) until every remaining particle has at least that many.
/// Returns a mask over particles: 1 = non-rattler (kept), 0 = rattler.
std::vector<std::uint8_t> non_rattler_mask(std::size_t n, std::span<const Contact> contacts, int min_contacts = 4);

}  // namespace granmix
