#pragma once
// Harmonic bond: force k (r - r_eq) along the pair, attractive when positive;
// energy k (r - r_eq)^2 / 2. Units: k in k, lengths in d.
// BondElastic is the bond law (bond_law.hpp) of harmonic bonds that never
// yield: r_eq = r0, and e_p is not read.
#include "core/effects/bond_law.hpp"

namespace gp {

struct BondHarmonic {
  double k;
  double force(double r, double r_eq) const { return k * (r - r_eq); }
  double energy(double r, double r_eq) const {
    const double s = r - r_eq;
    return 0.5 * k * s * s;
  }
};

struct BondElastic {
  static constexpr PlasticRule rule = PlasticRule::none;
  static bool chosen(const Effects& fx, const Model&) { return !fx.plasticity; }
  BondHarmonic spring;
  explicit BondElastic(const Model& m) : spring{m.k} {}
  static double r_eq(double r0, double /*e_p*/) { return r0; }
  double force(double r, double r_eq) const { return spring.force(r, r_eq); }
  double energy(double r, double r_eq) const { return spring.energy(r, r_eq); }
};

}  // namespace gp
