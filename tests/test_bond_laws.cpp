// What every bond law of BondLaws (core/effects/bond_laws.hpp) owes the
// generic bond loops (core/effects/bond_law.hpp): a force that is the
// derivative of its energy, a bond at rest that neither yields nor pulls
// (the half list's pad lanes), and exactly one law chosen per scene. A new
// law is held to these by being in the list; its own closed form and the
// loops' bits are its golden test beside these (tests/test_forces.cpp,
// tests/test_bond_plasticity.cpp).
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <tuple>
#include <utility>

#include "core/effects/bond_laws.hpp"

using namespace gp;

namespace {

template <class F>
void for_each_law(F&& f) {
  [&]<std::size_t... I>(std::index_sequence<I...>) { (f.template operator()<BondLawAt<I>>(I), ...); }
  (std::make_index_sequence<bond_law_count>{});
}

Model plastic_model() {
  Model m;
  m.k = 1.7;
  m.eps_p = 0.05;
  return m;
}

}  // namespace

TEST_CASE("Every bond law's force is the derivative of its energy", "[forces]") {
  for_each_law([]<class Law>(std::size_t index) {
    INFO("law " << index);
    const Law law(plastic_model());
    for (const double r_eq : {1.0, 1.03, 0.96})
      for (double r = 0.8; r < 1.2; r += 0.0137) {
        const double h = 1e-6;
        const double numeric = (law.energy(r + h, r_eq) - law.energy(r - h, r_eq)) / (2 * h);
        // central difference: truncation h^2 E'''/6 (0 for a quadratic) plus
        // round-off about 1e-16 E / h, E <= 0.05 here: 1e-11 at most
        CHECK(std::fabs(law.force(r, r_eq) - numeric) < 1e-9);
      }
  });
}

TEST_CASE("A bond at rest neither yields nor pulls under every bond law", "[forces]") {
  for_each_law([]<class Law>(std::size_t index) {
    INFO("law " << index);
    const Law law(plastic_model());
    for (const double r0 : {1.0, 0.93, 1.41}) {
      const double r_eq = law.r_eq(r0, 0.0);
      CHECK(r_eq == r0);
      CHECK(law.force(r0, r_eq) == 0.0);
      CHECK(law.energy(r0, r_eq) == 0.0);
      if constexpr (Law::rule == PlasticRule::clamp) CHECK(law.clamp(r0, r0, 0.0) == 0.0);
      if constexpr (Law::rule == PlasticRule::screened) {
        CHECK(law.screen(r0, r0, 0.0) == 0);
        double e_p = 0.0;
        CHECK_FALSE(law.update(r0, r0, e_p));
        CHECK(e_p == 0.0);
      }
    }
  });
}

TEST_CASE("Exactly one bond law is chosen for each scene: elastic - cap r0 - cap r_eq", "[forces]") {
  Effects fx = Effects::paper();
  Model m;
  fx.plasticity = false;
  CHECK(bond_law_index(fx, m) == 0);
  fx.plasticity = true;
  m.cap = PlasticCap::r0;
  CHECK(bond_law_index(fx, m) == 1);
  m.cap = PlasticCap::r_eq;
  CHECK(bond_law_index(fx, m) == 2);
  CHECK(BondLawAt<0>::rule == PlasticRule::none);
  CHECK(BondLawAt<1>::rule == PlasticRule::clamp);
  CHECK(BondLawAt<2>::rule == PlasticRule::screened);
}
