#pragma once
// The bond loop that computes each bond once (the half list of
// BondHalfList), for the force calls that tally nothing (all steps but the
// thermo rows).
//
// bond_half_forces: for each bond b = (i, j), i < j, of a block of
// particles i: the force on i, s d with d = image(x_j - x_i), and the cap r0
// yield rule applied to all copies of its e_p. The bonds are gathered
// particle by particle into chunks of `chunk` bonds that run across rows
// (pad lanes of the last hold a unit bond at rest, which neither yields nor
// pulls), so the vector pass runs full width with no remainder loop. Then,
// in bond order, +s d is added to f_i and -s d to f_j.
//
// The same bits as bond_rows. The row of j computes image(x_i - x_j) =
// -image(x_j - x_i) to the bit, so the same r and s, and its term
// s (-d) = -(s d) exactly. A thread sweeps its particles in increasing
// order, so every particle receives its entries in row order, starting
// from zero: first the bonds to lower partners (computed earlier in the
// sweep, in the order of those partners, which is the row's), then its own
// bonds to higher ones. Only a particle with a partner in another thread's
// range would receive out of order; it is "held": its bonds' forces are
// kept in fb and bond_half_sums adds its row, in row order, after the
// barrier. Which particles are held depends on the thread count, what they
// sum does not. Both copies of e_p are equal (bond_rows moves them alike),
// and so is the bond's own copy in BondHalfList::e_p, which the yield rule
// reads (contiguous; gathering the entries' copies cost more than the
// arithmetic the half list saves).
#include <algorithm>
#include <cmath>

#include "core/forces/bond_loop.hpp"

namespace gp {

struct BondHalfArgs {
  const Vec3* x;
  const Vec3* v;
  const std::uint32_t* first;  // bonds of particle i: [first[i], first[i+1])
  const std::uint32_t* bj;
  const std::uint32_t* upper;
  const std::uint32_t* lower;
  const double* r0;  // per bond (BondHalfList::r0)
  double* e_p;       // per entry
  double* half_e_p;  // per bond (BondHalfList::e_p)
  std::uint8_t* activated;
  Vec3* f;                   // particle forces: bond forces are added here as they are computed
  Vec3* fb;                  // force of bond b on its lower end i, kept for the held particles
  const std::uint8_t* held;  // particles of this thread's range whose rows are summed after the barrier
  std::size_t own_lo, own_hi;  // this thread's particles
  bool all_own;                // the range is every particle and none is held
  BondHarmonic spring;
  BondPlastic plastic;
  PairDamping damping;
};

template <PlasticRule Rule, bool Damped, bool Triclinic, bool Watch>
void bond_half_forces(const BondHalfArgs& a, const Box& box, std::size_t i0, std::size_t i1, ForceTally& t) {
  static_assert(Rule != PlasticRule::screened, "the cap r_eq runs in bond_rows");
  constexpr std::size_t chunk = 32;
  const PeriodicImage<Triclinic> image(box);
  alignas(64) double dx[chunk], dy[chunk], dz[chunk], dvx[chunk], dvy[chunk], dvz[chunk];
  alignas(64) double r0_[chunk], ep_[chunk], epn_[chunk], fx[chunk], fy[chunk], fz[chunk];
  alignas(64) std::int64_t flag[chunk];
  std::uint32_t lower_end[chunk];
  double watched = 0.0;
  // 2. and 3. for the m gathered bonds c, c + 1, ...: pad lanes hold a unit
  //    bond at rest; forces vectorised over the whole chunk (the formulas of
  //    bond_rows); then the results and the yielded bonds' copies of e_p
  auto flush = [&](std::size_t c, std::size_t m) {
    for (std::size_t q = m; q < chunk; ++q) {
      dx[q] = 1.0; dy[q] = 0.0; dz[q] = 0.0;
      dvx[q] = 0.0; dvy[q] = 0.0; dvz[q] = 0.0;
      r0_[q] = 1.0; ep_[q] = 0.0;
    }
    std::int64_t any_flag = 0;
#pragma omp simd reduction(+ : any_flag) reduction(max : watched)
    for (std::size_t q = 0; q < chunk; ++q) {
      const Vec3 d = image(Vec3{dx[q], dy[q], dz[q]});
      const double r = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
      double r_eq = r0_[q];
      if constexpr (Watch) watched = std::max(watched, std::fabs(r - r0_[q]) / r0_[q]);
      if constexpr (Rule == PlasticRule::clamp) {
        const double moved = a.plastic.clamp_r0(r, r0_[q], ep_[q]);
        const std::int64_t yielded = moved != ep_[q];
        epn_[q] = moved;
        flag[q] = yielded;
        any_flag += yielded;
        r_eq = BondPlastic::r_eq(r0_[q], moved);
      }
      double ddv = 0.0;
      if constexpr (Damped) ddv = d.x * dvx[q] + d.y * dvy[q] + d.z * dvz[q];
      const double s = detail::bond_force_over_r<Damped>(a.spring, a.damping, r, r_eq, ddv);
      fx[q] = s * d.x; fy[q] = s * d.y; fz[q] = s * d.z;
    }
    // In bond order, which is row order for every particle: bond (p, j) adds
    // to p after all bonds (p', p) with p' < p, and to j after (p', j) with
    // p' < p. A held particle's share is kept in fb instead.
    if (a.all_own) {  // one range, nothing held: no checks
      for (std::size_t q = 0; q < m; ++q) {
        const std::uint32_t p = lower_end[q], j = a.bj[c + q];
        a.f[p].x += fx[q]; a.f[p].y += fy[q]; a.f[p].z += fz[q];
        a.f[j].x -= fx[q]; a.f[j].y -= fy[q]; a.f[j].z -= fz[q];
      }
    } else {
      for (std::size_t q = 0; q < m; ++q) {
        const std::uint32_t p = lower_end[q], j = a.bj[c + q];
        const bool add_p = !a.held[p];
        const bool add_j = j < a.own_hi && !a.held[j];
        if (add_p) { a.f[p].x += fx[q]; a.f[p].y += fy[q]; a.f[p].z += fz[q]; }
        if (add_j) { a.f[j].x -= fx[q]; a.f[j].y -= fy[q]; a.f[j].z -= fz[q]; }
        if (!add_p || !add_j) a.fb[c + q] = {fx[q], fy[q], fz[q]};
      }
    }
    if constexpr (Rule == PlasticRule::clamp) {
      if (any_flag) {
        for (std::size_t q = 0; q < m; ++q) {
          if (!flag[q]) continue;
          a.e_p[a.upper[c + q]] = epn_[q]; a.e_p[a.lower[c + q]] = epn_[q]; a.half_e_p[c + q] = epn_[q];
          a.activated[a.upper[c + q]] = 1; a.activated[a.lower[c + q]] = 1;
        }
      }
    }
  };
  // 1. gather, particle by particle (each lower end loaded once), the bonds'
  //    other ends and state into the chunk
  std::size_t c = a.first[i0], q = 0;
  for (std::size_t i = i0; i < i1; ++i) {
    const Vec3 xi = a.x[i];
    Vec3 vi;
    if constexpr (Damped) vi = a.v[i];
    for (std::size_t b = a.first[i]; b < a.first[i + 1]; ++b) {
      const Vec3& xj = a.x[a.bj[b]];
      dx[q] = xj.x - xi.x; dy[q] = xj.y - xi.y; dz[q] = xj.z - xi.z;
      if constexpr (Damped) {
        const Vec3& vj = a.v[a.bj[b]];
        dvx[q] = vj.x - vi.x; dvy[q] = vj.y - vi.y; dvz[q] = vj.z - vi.z;
      }
      r0_[q] = a.r0[b];
      if constexpr (Rule == PlasticRule::clamp) ep_[q] = a.half_e_p[b];
      lower_end[q] = std::uint32_t(i);
      if (++q == chunk) {
        flush(c, chunk);
        c += chunk;
        q = 0;
      }
    }
  }
  if (q > 0) flush(c, q);
  if constexpr (Watch) t.max_bond_strain = std::max(t.max_bond_strain, watched);
}

// Each particle's bond force: its row summed in row order, assigned to f.
inline void bond_half_sums(const Vec3* fb, const std::uint32_t* offset, const std::uint32_t* split,
                           const std::uint32_t* slot, Vec3* f, std::size_t i0, std::size_t i1) {
  for (std::size_t i = i0; i < i1; ++i) {
    Vec3 fi{0, 0, 0};
    for (std::uint32_t k = offset[i]; k < split[i]; ++k) {
      const Vec3& g = fb[slot[k]];
      fi.x -= g.x; fi.y -= g.y; fi.z -= g.z;
    }
    for (std::uint32_t k = split[i]; k < offset[i + 1]; ++k) {
      const Vec3& g = fb[slot[k]];
      fi.x += g.x; fi.y += g.y; fi.z += g.z;
    }
    f[i] = fi;
  }
}

}  // namespace gp
