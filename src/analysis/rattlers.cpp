#include "granmix/rattlers.hpp"

namespace granmix {

std::vector<std::uint8_t> non_rattler_mask(std::size_t n, std::span<const Contact> contacts, int min_contacts) {
  // adjacency in CSR form, then a work-list peel (each removal lowers its neighbours' degree)
  std::vector<std::uint32_t> start(n + 1, 0), adj(2 * contacts.size());
  for (const auto& c : contacts) { ++start[c.i + 1]; ++start[c.j + 1]; }
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  for (const auto& c : contacts) { adj[fill[c.i]++] = c.j; adj[fill[c.j]++] = c.i; }
  std::vector<int> degree(n);
  std::vector<std::uint8_t> keep(n, 1);
  std::vector<std::uint32_t> work;
  for (std::size_t i = 0; i < n; ++i) {
    degree[i] = int(start[i + 1] - start[i]);
    if (degree[i] < min_contacts) { keep[i] = 0; work.push_back(std::uint32_t(i)); }
  }
  while (!work.empty()) {
    const std::uint32_t i = work.back();
    work.pop_back();
    for (std::uint32_t a = start[i]; a < start[i + 1]; ++a) {
      const std::uint32_t j = adj[a];
      if (keep[j] && --degree[j] < min_contacts) { keep[j] = 0; work.push_back(j); }
    }
  }
  return keep;
}

}  // namespace granmix
