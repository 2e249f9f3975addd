#pragma once
// What the generic bond loops (core/forces/bond_loop.hpp, and the half list
// of core/cpu/bond_half.hpp) ask of a bond law, HOOMD's evaluator pattern:
// the loops gather each bond's geometry (its length r after the minimum
// image, its rest length r0 and plastic strain e_p) and sum the forces in
// row order; the law, a template parameter, says what the bond does. A law:
//   - is built from the model, `explicit Law(const Model&)`, once per
//     kernel call, and chosen by `static bool chosen(const Effects&, const
//     Model&)` (exactly one law of BondLaws, bond_laws.hpp, is chosen);
//   - says how the loops apply its yield rule, `static constexpr
//     PlasticRule rule`, and gives what that rule needs:
//       clamp:    `double clamp(r, r0, e_p)`, the new e_p, branch-free (the
//                 vector pass applies it to every bond);
//       screened: `std::int64_t screen(r, r0, e_p)`, 1 where `update` may
//                 move e_p (never 0 where it would), and `bool update(r,
//                 r0, double& e_p)`, the exact rule (a scalar pass);
//   - gives `r_eq(r0, e_p)`, the length about which the bond pulls, and
//     `force(r, r_eq)` (attractive when positive) and `energy(r, r_eq)`.
// A bond at rest (r = r0, e_p = 0) neither yields nor pulls: the half
// list's pad lanes rely on it.
#include <concepts>
#include <cstdint>

#include "core/effects/effect_table.hpp"
#include "core/state/model.hpp"

namespace gp {

// How the bond loops apply a law's yield rule: not at all, as a vectorised
// clamp, or screened in the vector pass and exact in a scalar one.
enum class PlasticRule { none, clamp, screened };

template <class L>
concept BondLaw = requires(const L& law, const Model& m, const Effects& fx, double r, double r0, double e_p) {
  L(m);
  { L::rule } -> std::convertible_to<PlasticRule>;
  { L::chosen(fx, m) } -> std::same_as<bool>;
  { law.r_eq(r0, e_p) } -> std::same_as<double>;
  { law.force(r, r0) } -> std::same_as<double>;
  { law.energy(r, r0) } -> std::same_as<double>;
}
&&(L::rule != PlasticRule::clamp ||
   requires(const L& law, double r, double r0, double e_p) {
     { law.clamp(r, r0, e_p) } -> std::same_as<double>;
   }) &&
    (L::rule != PlasticRule::screened || requires(const L& law, double r, double r0, double& e_p) {
      { law.screen(r, r0, e_p) } -> std::same_as<std::int64_t>;
      { law.update(r, r0, e_p) } -> std::same_as<bool>;
    });

}  // namespace gp
