#pragma once
// The generic contact loop: each particle walks its row of candidate
// contacts (non-bonded, seen through a fixed periodic image) and adds the
// repulsion of those closer than d to its force, in row order.
#include <cmath>

#include "core/effects/contact_cubic.hpp"
#include "core/effects/contact_harmonic.hpp"
#include "core/effects/pair_damping.hpp"
#include "core/forces/tally.hpp"
#include "core/neighbor/contact_list.hpp"

namespace gp {

struct ContactLoopArgs {
  const Vec3* x;
  const Vec3* v;
  Vec3* f;
  const std::uint32_t* offset;
  const ContactEntry* entries;
  ContactHarmonic harmonic;
  ContactCubic cubic;
  PairDamping damping;
  double d;  // contact range
};

template <bool Cubic, bool Damped, bool Weighted, bool Tally>
void contact_rows(const ContactLoopArgs& a, const Box& box, std::size_t i0, std::size_t i1, TallySums& t) {
  const double d2 = a.d * a.d;
  for (std::size_t i = i0; i < i1; ++i) {
    const Vec3 xi = a.x[i];
    Vec3 vi;
    if constexpr (Damped) vi = a.v[i];
    Vec3 fi = a.f[i];
    // loop over the candidate contacts of particle i
    for (std::uint32_t k = a.offset[i]; k < a.offset[i + 1]; ++k) {
      const ContactEntry e = a.entries[k];
      const Vec3 shift = box.h_times({double(e.ix), double(e.iy), double(e.iz)});
      const Vec3 d = (a.x[e.j] - xi) + shift;  // from i to the image of j
      const double r2 = norm2(d);
      if (r2 >= d2) continue;
      const double r = std::sqrt(r2);
      const double overlap = a.d - r;
      double F = a.harmonic.force(overlap);  // repulsive when positive
      if constexpr (Cubic) F += a.cubic.force(overlap);
      if constexpr (Damped) {
        double g = a.damping.force(dot(d, a.v[e.j] - vi) / r);
        if constexpr (Weighted) g *= PairDamping::weight(r, a.d);
        F -= g;
      }
      const double s = F / r;
      fi -= s * d;
      if constexpr (Tally) {
        double u = a.harmonic.energy(overlap);
        if constexpr (Cubic) u += a.cubic.energy(overlap);
        t.e_contact += 0.5 * u;
        t.virial.add_outer(d, d, 0.5 * s);
        ++t.contact_entries;
      }
    }
    a.f[i] = fi;
  }
}

}  // namespace gp
