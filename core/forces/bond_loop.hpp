#pragma once
// The generic bond loop: each particle walks its own row of bonds and sums
// the forces on itself in row order. Compile-time switches decide once what
// the loop computes, so an elastic run pays nothing for plasticity and an
// undamped one reads no velocities.
#include <cmath>

#include "core/effects/bond_harmonic.hpp"
#include "core/effects/bond_plastic.hpp"
#include "core/effects/pair_damping.hpp"
#include "core/forces/tally.hpp"
#include "core/state/bonds.hpp"
#include "core/state/box.hpp"

namespace gp {

struct BondLoopArgs {
  const Vec3* x;
  const Vec3* v;
  Vec3* f;
  const std::uint32_t* offset;
  const std::uint32_t* partner;
  const double* r0;
  double* e_p;
  std::uint8_t* activated;
  BondHarmonic spring;
  BondPlastic plastic;
  PairDamping damping;
};

template <bool Plastic, bool Damped, bool Tally, bool Triclinic>
void bond_rows(const BondLoopArgs& a, const Box& box, std::size_t i0, std::size_t i1, ForceTally& t) {
  const PeriodicImage<Triclinic> image(box);
  for (std::size_t i = i0; i < i1; ++i) {
    const Vec3 xi = a.x[i];
    Vec3 vi;
    if constexpr (Damped) vi = a.v[i];
    Vec3 fi{0, 0, 0};
    // loop over the bonds of particle i
    for (std::uint32_t k = a.offset[i]; k < a.offset[i + 1]; ++k) {
      const std::uint32_t j = a.partner[k];
      const Vec3 d = image(a.x[j] - xi);  // from i to j
      const double r = std::sqrt(norm2(d));
      double r_eq = a.r0[k];
      if constexpr (Plastic) {
        // yield first, then take the force with the updated r_eq
        double e_p = a.e_p[k];
        if (a.plastic.update(r, r_eq, e_p)) {
          a.e_p[k] = e_p;
          a.activated[k] = 1;
          if constexpr (Tally) ++t.yield_entries;
        }
        r_eq = BondPlastic::r_eq(r_eq, e_p);
      }
      const double inv_r = 1.0 / r;
      double F = a.spring.force(r, r_eq);  // attractive when positive
      if constexpr (Damped) F += a.damping.force(dot(d, a.v[j] - vi) * inv_r);
      const double s = F * inv_r;
      fi += s * d;
      if constexpr (Tally) {
        // each bond is met twice: half its energy and virial per visit
        t.e_bond += 0.5 * a.spring.energy(r, r_eq);
        t.virial.add_outer(d, d, -0.5 * s);
      }
    }
    a.f[i] = fi;
  }
}

}  // namespace gp
