// The registry of contact laws (granmix/contact_law.hpp): a law by its name, and the names.
#include "granmix/contact_law.hpp"

#include <stdexcept>
#include <utility>

namespace granmix {

namespace {
template <std::size_t I = 0>
ContactLaw law_by_name(const Material& m) {
  if constexpr (I == std::variant_size_v<ContactLaw>) {
    std::string names;
    for (const auto& n : contact_law_names()) names += (names.empty() ? "" : ", ") + n;
    throw std::invalid_argument("material.law = \"" + m.law + "\": not a contact law (known: " + names + ")");
  } else {
    using Law = std::variant_alternative_t<I, ContactLaw>;
    if (m.law == Law::name) return ContactLaw(std::in_place_index<I>, Law(m));
    return law_by_name<I + 1>(m);
  }
}
template <std::size_t... I>
std::vector<std::string> names_of(std::index_sequence<I...>) {
  return {std::variant_alternative_t<I, ContactLaw>::name...};
}
}  // namespace

ContactLaw make_contact_law(const Material& material) { return law_by_name(material); }

std::vector<std::string> contact_law_names() {
  return names_of(std::make_index_sequence<std::variant_size_v<ContactLaw>>{});
}

}  // namespace granmix
