#pragma once
// The generic bond loop: each particle walks its own row of bonds and sums
// the forces on itself in row order. The bond law is a template parameter
// (an evaluator, core/effects/bond_law.hpp): the loop holds the geometry,
// the order of the sums and where e_p is stored, the law every formula of
// force, energy and yield. Compile-time switches decide once what the loop
// computes, so an elastic run pays nothing for plasticity and an undamped
// one reads no velocities.
//
// A row is processed in chunks of up to `chunk` bonds, in three passes:
//   1. gather the partners' positions (and velocities) into small local
//      arrays (scalar loads);
//   2. compute every bond's force in a loop over those arrays that the
//      compiler vectorises (sqrt, one division, rounding of the minimum
//      image, all IEEE-exact, so a lane computes the same bits as a scalar);
//      a law whose rule is the clamp (the cap r0, the default) applies its
//      yield rule here, branch-free, with masked stores, since under
//      compaction yielded bonds sit on the yield surface step after step; a
//      screened one (the cap r_eq) is only screened here, conservatively;
//   3. for the bonds the screen flagged, apply the exact yield rule and
//      recompute that bond's force with the same formula; then add the
//      forces in row order.
// With Watch, pass 2 also takes the largest |r - r0|/r0 of the rows, with the
// very r and the very expression the cap r0 uses for an unyielded bond, so
// "watched maximum <= eps_p" means exactly "no bond would have yielded at
// eps_p" (shared trajectories, issue 7), whatever law the run itself uses.
// The order of additions is the row order whatever the vector width, so the
// result does not depend on the machine's SIMD or the thread count.
#include <algorithm>
#include <cmath>

#include "core/effects/bond_law.hpp"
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
  double* half_e_p;           // BondHalfList::e_p, kept equal (null: no half list)
  const std::uint32_t* slot;  // BondHalfList::slot
  const Model* model;         // the bond law's parameters
  PairDamping damping;
};

namespace detail {

// One bond's force over r (s = F / r), attractive when positive: the law's
// force plus the pair damping; the single formula the vector passes (here
// and in bond_half.hpp) and the scalar fix-up use.
template <bool Damped, class Law>
inline double bond_force_over_r(const Law& law, const PairDamping& damping, double r, double r_eq, double d_dot_dv) {
  const double inv_r = 1.0 / r;
  double F = law.force(r, r_eq);
  if constexpr (Damped) F += damping.force(d_dot_dv * inv_r);
  return F * inv_r;
}

}  // namespace detail

template <BondLaw Law, bool Damped, bool Tally, bool Triclinic, bool Watch>
void bond_rows(const BondLoopArgs& a, const Box& box, std::size_t i0, std::size_t i1, TallySums& t) {
  constexpr std::uint32_t chunk = 32;
  constexpr PlasticRule Rule = Law::rule;
  constexpr bool Screened = Rule == PlasticRule::screened;
  const Law law(*a.model);
  const PeriodicImage<Triclinic> image(box);
  // The screen (Law::screen) may flag a bond the exact yield rule then
  // leaves alone, never the reverse.
  alignas(64) double dx[chunk], dy[chunk], dz[chunk], dvx[chunk], dvy[chunk], dvz[chunk];
  alignas(64) double r_[chunk], req_[chunk], s_[chunk], epn_[chunk];
  alignas(64) std::int64_t flag[chunk];
  for (std::size_t i = i0; i < i1; ++i) {
    const Vec3 xi = a.x[i];
    Vec3 vi;
    if constexpr (Damped) vi = a.v[i];
    Vec3 fi{0, 0, 0};
    // loop over the bonds of particle i, a chunk at a time
    for (std::uint32_t k0 = a.offset[i]; k0 < a.offset[i + 1]; k0 += chunk) {
      const std::uint32_t m = std::min(chunk, a.offset[i + 1] - k0);
      const std::uint32_t* partner = a.partner + k0;
      const double* r0 = a.r0 + k0;
      // 1. gather
      for (std::uint32_t q = 0; q < m; ++q) {
        const Vec3& xj = a.x[partner[q]];
        dx[q] = xj.x - xi.x;
        dy[q] = xj.y - xi.y;
        dz[q] = xj.z - xi.z;
        if constexpr (Damped) {
          const Vec3& vj = a.v[partner[q]];
          dvx[q] = vj.x - vi.x;
          dvy[q] = vj.y - vi.y;
          dvz[q] = vj.z - vi.z;
        }
      }
      // 2. forces, vectorised
      double* e_p = a.e_p + k0;
      std::uint8_t* activated = a.activated + k0;
      std::int64_t any_flag = 0;
      double watched = 0.0;
#pragma omp simd reduction(+ : any_flag) reduction(max : watched)
      for (std::uint32_t q = 0; q < m; ++q) {
        const Vec3 d = image(Vec3{dx[q], dy[q], dz[q]});
        dx[q] = d.x;
        dy[q] = d.y;
        dz[q] = d.z;
        const double r = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
        double ep_now = 0.0;  // a law without a yield rule reads no e_p
        if constexpr (Watch) watched = std::max(watched, std::fabs(r - r0[q]) / r0[q]);
        if constexpr (Rule == PlasticRule::clamp) {
          const double ep = e_p[q];
          const double moved = law.clamp(r, r0[q], ep);
          const std::int64_t yielded = moved != ep;
          // the vector pass writes only local arrays; the yielded bonds'
          // e_p and activated are stored after it, so an elastic step
          // writes nothing (a byte store here would make the compiler pick
          // 32-lane vectors, too wide for rows of 15, and a masked store of
          // e_p keeps it from vectorising at all)
          epn_[q] = moved;
          flag[q] = yielded;
          any_flag += yielded;
          ep_now = moved;
        }
        if constexpr (Screened) {
          const double ep = e_p[q];
          const std::int64_t fl = law.screen(r, r0[q], ep);
          flag[q] = fl;
          any_flag += fl;
          ep_now = ep;
        }
        const double r_eq = law.r_eq(r0[q], ep_now);
        double ddv = 0.0;
        if constexpr (Damped) ddv = d.x * dvx[q] + d.y * dvy[q] + d.z * dvz[q];
        r_[q] = r;
        req_[q] = r_eq;
        s_[q] = detail::bond_force_over_r<Damped>(law, a.damping, r, r_eq, ddv);
      }
      if constexpr (Watch) t.max_bond_strain = std::max(t.max_bond_strain, watched);
      // 3. exact yield rule for the flagged bonds (plasticity first, then the
      //    force with the updated r_eq), then the sum in row order
      if constexpr (Rule == PlasticRule::clamp) {
        if (any_flag) {
          for (std::uint32_t q = 0; q < m; ++q)
            if (flag[q]) {
              e_p[q] = epn_[q];
              activated[q] = 1;
              if (a.half_e_p && partner[q] > i) a.half_e_p[a.slot[k0 + q]] = epn_[q];
            }
          if constexpr (Tally) t.yield_entries += std::uint64_t(any_flag);
        }
      }
      if constexpr (Screened) {
        if (any_flag) {
          for (std::uint32_t q = 0; q < m; ++q) {
            if (!flag[q]) continue;
            double ep = a.e_p[k0 + q];
            if (!law.update(r_[q], r0[q], ep)) continue;
            a.e_p[k0 + q] = ep;
            a.activated[k0 + q] = 1;
            if (a.half_e_p && partner[q] > i) a.half_e_p[a.slot[k0 + q]] = ep;
            if constexpr (Tally) ++t.yield_entries;
            req_[q] = law.r_eq(r0[q], ep);
            double ddv = 0.0;
            if constexpr (Damped) ddv = dx[q] * dvx[q] + dy[q] * dvy[q] + dz[q] * dvz[q];
            s_[q] = detail::bond_force_over_r<Damped>(law, a.damping, r_[q], req_[q], ddv);
          }
        }
      }
      for (std::uint32_t q = 0; q < m; ++q) {
        fi.x += s_[q] * dx[q];
        fi.y += s_[q] * dy[q];
        fi.z += s_[q] * dz[q];
        if constexpr (Tally) {
          // each bond is met twice: half its energy and virial per visit
          t.e_bond += 0.5 * law.energy(r_[q], req_[q]);
          t.virial.add_outer({dx[q], dy[q], dz[q]}, {dx[q], dy[q], dz[q]}, -0.5 * s_[q]);
        }
      }
    }
    a.f[i] = fi;
  }
}

}  // namespace gp
