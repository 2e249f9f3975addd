#pragma once
// The bond laws the kernels are compiled for (bond_law.hpp), and which one a
// scene's effects and model choose. A new law is one effect file and one
// entry here (see docs/architecture.md, "How to add an effect").
#include <cstddef>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "core/effects/bond_harmonic.hpp"
#include "core/effects/bond_plastic.hpp"

namespace gp {

using BondLaws = std::tuple<BondElastic, BondHarmonicPlastic<PlasticCap::r0>, BondHarmonicPlastic<PlasticCap::r_eq>>;
inline constexpr std::size_t bond_law_count = std::tuple_size_v<BondLaws>;
template <std::size_t I>
using BondLawAt = std::tuple_element_t<I, BondLaws>;

// The index in BondLaws of the one law that `chosen` picks; throws
// std::logic_error when none or more than one does (laws that overlap).
inline std::size_t bond_law_index(const Effects& fx, const Model& m) {
  return [&]<std::size_t... I>(std::index_sequence<I...>) {
    static_assert((BondLaw<BondLawAt<I>> && ...));
    std::size_t found = bond_law_count, count = 0;
    ((BondLawAt<I>::chosen(fx, m) && (found = I, ++count, true)), ...);
    if (count != 1) throw std::logic_error("bond_law_index: the effects and model choose no bond law, or several");
    return found;
  }
  (std::make_index_sequence<bond_law_count>{});
}

}  // namespace gp
