#pragma once
// The bond loop that computes each bond once (the half list of
// BondHalfList), for the force calls that tally nothing (all steps but the
// thermo rows).
//
// bond_half_forces: for each bond b = (i, j), i < j, of a block of
// particles i: the force on i, s d with d = image(x_j - x_i), and the bond
// law's yield rule (a template parameter, core/effects/bond_law.hpp; none or
// the clamp, the cap r0) applied to all copies of its e_p. The bonds are
// gathered, in bond order, into chunks of `chunk` bonds that run across rows (pad lanes
// of the last hold a unit bond at rest, which neither yields nor pulls), so
// the vector pass runs full width with no remainder loop. Then, in bond
// order, +s d is added to f_i and -s d to f_j, interleaved with the gather
// of the next chunk into a second chunk: the two touch different arrays,
// and the core overlaps the scatter's loads and stores of f with the
// gather's loads of x and v (measured against the gather and scatter one
// after the other: docs/performance.md).
//
// The same bits as bond_rows. The row of j computes image(x_i - x_j) =
// -image(x_j - x_i) to the bit, so the same r and s, and its term
// s (-d) = -(s d) exactly. A thread sweeps its particles in increasing
// order, so every particle receives its entries in row order: first the
// bonds to lower partners (computed earlier in the sweep, in the order of
// those partners, which is the row's), then its own bonds to higher ones.
// Only the bonds to partners below the thread's range would come out of
// order; they are the head of the row, and bond_cross_list sums them first,
// computing each as the row of bond_rows does, so the particle's force
// starts from exactly the row's partial sum. Those bonds are computed by
// both threads (the lower end's adds only to the lower end, whose range
// it is), so no thread waits for another. Both copies of e_p are equal
// (bond_rows moves them alike), and so is the bond's own copy in
// BondHalfList::e_p: the lower end's thread reads and moves that copy and
// the upper entry, the upper end's the lower entry (each the same update
// of the same value), so the two never touch the same e_p.
#include <algorithm>
#include <cmath>
#include <type_traits>

#include "core/forces/bond_loop.hpp"

namespace gp {

struct BondHalfArgs {
  const Vec3* x;
  const Vec3* v;
  const std::uint32_t* first;  // bonds of particle i: [first[i], first[i+1])
  const std::uint64_t* ends;   // both ends of each bond as byte offsets (BondHalfList::ends)
  const std::uint32_t* upper;
  const std::uint32_t* lower;
  const double* r0;  // per bond (BondHalfList::r0)
  double* e_p;       // per entry
  double* half_e_p;  // per bond (BondHalfList::e_p)
  std::uint8_t* activated;
  Vec3* f;                     // particle forces: bond forces are added here as they are computed
  std::size_t own_lo, own_hi;  // this thread's particles
  bool all_own;                // the range ends at the last particle: every upper end is this thread's
  const Model* model;          // the bond law's parameters
  PairDamping damping;
  bool zero_f = true;  // bond_cross_list starts the range's forces from zero (else they are zero already)
};

// A chunk of bonds for the vector pass. It holds e = x_i - x_j = -d for a
// bond (i, j) seen from i (so that the gather subtracts the partner straight
// from memory): image(e) = -image(d), the same r and s, and s e = -(s d)
// to the bit. The x and y components lie side by side (dxy, dvxy, fxy), as
// in a Vec3, so that the gather and the scatter move them as one 16-byte
// pair: the interleaved loop is bound by the core's three memory operations
// per cycle, and the pairs take it from 33 to 26 per bond (the vector pass
// separates and joins them with permutes); loading both ends of a bond at
// once (BondHalfList::ends) takes it to 24.
struct BondChunk {
  static constexpr std::size_t size = 32;
  alignas(64) double dxy[2 * size], dz[size], dvxy[2 * size], dvz[size];
  alignas(64) double r0[size], e_p[size], e_p_new[size], fxy[2 * size], fz[size];
  alignas(64) std::int64_t flag[size];
};

// The vector pass over the m gathered bonds of ch (pad lanes from m on hold
// a unit bond at rest, which neither yields nor pulls), with r0 and e_p read
// from r0s and eps (ch's own arrays, or the bonds' contiguous ones for a full
// chunk): the formulas of bond_rows (the law's), fx, fy, fz = s e (minus the
// force on i); the yield rule's new e_p and flags in ch; returns the number
// yielded.
template <BondLaw Law, bool Damped, bool Triclinic, bool Watch>
std::int64_t bond_chunk_forces(BondChunk& ch, std::size_t m, const double* r0s, const double* eps,
                               const PeriodicImage<Triclinic>& image, const Law& law, const PairDamping& damping,
                               double& watched) {
  constexpr std::size_t chunk = BondChunk::size;
  constexpr PlasticRule Rule = Law::rule;
  static_assert(Rule != PlasticRule::screened, "a screened law runs in bond_rows");
  if (m < chunk) {
    for (std::size_t q = 0; q < m; ++q) {
      ch.r0[q] = r0s[q];
      ch.e_p[q] = eps[q];
    }
    for (std::size_t q = m; q < chunk; ++q) {
      ch.dxy[2 * q] = 1.0;
      ch.dxy[2 * q + 1] = 0.0;
      ch.dz[q] = 0.0;
      ch.dvxy[2 * q] = 0.0;
      ch.dvxy[2 * q + 1] = 0.0;
      ch.dvz[q] = 0.0;
      ch.r0[q] = 1.0;
      ch.e_p[q] = 0.0;
    }
    r0s = ch.r0;
    eps = ch.e_p;
  }
  std::int64_t any_flag = 0;
#pragma omp simd reduction(+ : any_flag) reduction(max : watched)
  for (std::size_t q = 0; q < chunk; ++q) {
    const Vec3 d = image(Vec3{ch.dxy[2 * q], ch.dxy[2 * q + 1], ch.dz[q]});
    const double r = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
    const double r0 = r0s[q];
    double ep_now = 0.0;  // a law without a yield rule reads no e_p
    if constexpr (Watch) watched = std::max(watched, std::fabs(r - r0) / r0);
    if constexpr (Rule == PlasticRule::clamp) {
      const double e_p = eps[q];
      const double moved = law.clamp(r, r0, e_p);
      const std::int64_t yielded = moved != e_p;
      ch.e_p_new[q] = moved;
      ch.flag[q] = yielded;
      any_flag += yielded;
      ep_now = moved;
    }
    const double r_eq = law.r_eq(r0, ep_now);
    double ddv = 0.0;
    if constexpr (Damped) ddv = d.x * ch.dvxy[2 * q] + d.y * ch.dvxy[2 * q + 1] + d.z * ch.dvz[q];
    const double s = detail::bond_force_over_r<Damped>(law, damping, r, r_eq, ddv);
    ch.fxy[2 * q] = s * d.x;
    ch.fxy[2 * q + 1] = s * d.y;
    ch.fz[q] = s * d.z;
  }
  return any_flag;
}

namespace detail {
// The record at byte offset `off` of an array of Vec3 (the ends of
// BondHalfList and CrossBonds address x, v and f with no index arithmetic).
template <class T>
[[gnu::always_inline]] inline T& at_offset(T* base, std::uint32_t off) {
  using Byte = std::conditional_t<std::is_const_v<T>, const char, char>;
  return *reinterpret_cast<T*>(reinterpret_cast<Byte*>(base) + off);
}

// Lane q of g from the ends e (byte offsets, the first in the low 32 bits):
// e = x_first - x_second, and the same of v when damped.
template <bool Damped>
[[gnu::always_inline]] inline void gather_ends(BondChunk& g, std::size_t q, std::uint64_t e, const Vec3* x,
                                               const Vec3* v) {
  const std::uint32_t oi = std::uint32_t(e), oj = std::uint32_t(e >> 32);
  const Vec3 &xi = at_offset(x, oi), &xj = at_offset(x, oj);
  g.dxy[2 * q] = xi.x - xj.x;
  g.dxy[2 * q + 1] = xi.y - xj.y;
  g.dz[q] = xi.z - xj.z;
  if constexpr (Damped) {
    const Vec3 &vi = at_offset(v, oi), &vj = at_offset(v, oj);
    g.dvxy[2 * q] = vi.x - vj.x;
    g.dvxy[2 * q + 1] = vi.y - vj.y;
    g.dvz[q] = vi.z - vj.z;
  }
}

// The pipeline of both bond passes over bonds [b0, b1), b0 < b1: 1. the
// first chunk's gather; then for each chunk 2. the vector pass,
// forces(ch, c, m), which returns the number yielded, 3. its scatter in
// bond order interleaved with the next chunk's gather (the two touch
// different arrays, and the core overlaps the scatter's loads and stores
// of f with the gather's loads of x and v), 4. yielded(ch, c, m) when any
// bond of the chunk yielded.
template <class Gather, class Forces, class Scatter, class Yielded>
[[gnu::always_inline]] inline void run_chunks(std::size_t b0, std::size_t b1, Gather&& gather_one, Forces&& forces,
                                              Scatter&& scatter_one, Yielded&& yielded) {
  constexpr std::size_t chunk = BondChunk::size;
  BondChunk chs[2];
  for (std::size_t q = 0, m0 = std::min(chunk, b1 - b0); q < m0; ++q) gather_one(chs[0], q, b0 + q);
  int cur = 0;
  for (std::size_t c = b0; c < b1; c += chunk) {
    BondChunk& ch = chs[cur];
    BondChunk& nx = chs[cur ^ 1];
    const std::size_t m = std::min(chunk, b1 - c);
    const std::int64_t any_flag = forces(ch, c, m);
    const std::size_t cn = c + chunk;
    const std::size_t mn = cn < b1 ? std::min(chunk, b1 - cn) : 0;
    if (m == chunk && mn == chunk) {
      for (std::size_t q = 0; q < chunk; ++q) {
        scatter_one(ch, q, c);
        gather_one(nx, q, cn + q);
      }
    } else {
      for (std::size_t q = 0; q < m; ++q) scatter_one(ch, q, c);
      for (std::size_t q = 0; q < mn; ++q) gather_one(nx, q, cn + q);
    }
    if (any_flag) yielded(ch, c, m);
    cur ^= 1;
  }
}
}  // namespace detail

template <BondLaw Law, bool Damped, bool Triclinic, bool Watch>
void bond_half_forces(const BondHalfArgs& a, const Box& box, std::size_t i0, std::size_t i1, TallySums& t) {
  constexpr PlasticRule Rule = Law::rule;
  static_assert(Rule != PlasticRule::screened, "a screened law runs in bond_rows");
  using detail::at_offset;
  const Law law(*a.model);
  const PeriodicImage<Triclinic> image(box);
  const Vec3* const x = a.x;
  const Vec3* const v = a.v;
  const std::uint64_t* const ends = a.ends;
  Vec3* const f = a.f;
  const std::uint64_t own_hi_off = std::uint64_t(a.own_hi) * sizeof(Vec3);
  double watched = 0.0;
  const std::size_t b0 = a.first[i0], b1 = a.first[i1];
  if (b1 <= b0) return;
  auto gather_one = [&](BondChunk & g, std::size_t q, std::size_t b) __attribute__((always_inline)) {
    detail::gather_ends<Damped>(g, q, ends[b], x, v);
  };
  auto forces = [&](BondChunk & ch, std::size_t c, std::size_t m) __attribute__((always_inline)) {
    return bond_chunk_forces<Law, Damped, Triclinic, Watch>(ch, m, a.r0 + c, a.half_e_p + c, image, law, a.damping,
                                                            watched);
  };
  // the scatter in bond order, which is row order for every particle: bond
  // (p, j) adds to p after all bonds (p', p) with p' < p, and to j after
  // (p', j) with p' < p (an upper end beyond the range is another thread's:
  // its bond_cross_list)
  auto scatter_one = [&](const BondChunk& ch, std::size_t q, std::size_t c) __attribute__((always_inline)) {
    const std::uint64_t e = ends[c + q];
    const std::uint32_t oj = std::uint32_t(e >> 32);
    Vec3& fp = at_offset(f, std::uint32_t(e));
    fp.x -= ch.fxy[2 * q];
    fp.y -= ch.fxy[2 * q + 1];
    fp.z -= ch.fz[q];
    if (a.all_own || oj < own_hi_off) {
      Vec3& fj = at_offset(f, oj);
      fj.x += ch.fxy[2 * q];
      fj.y += ch.fxy[2 * q + 1];
      fj.z += ch.fz[q];
    }
  };
  // the yielded bonds' copies of e_p
  auto yielded = [&](const BondChunk& ch, std::size_t c, std::size_t m) {
    if constexpr (Rule == PlasticRule::clamp) {
      for (std::size_t q = 0; q < m; ++q) {
        if (!ch.flag[q]) continue;
        const double e_p = ch.e_p_new[q];
        a.e_p[a.upper[c + q]] = e_p;
        a.half_e_p[c + q] = e_p;
        a.activated[a.upper[c + q]] = 1;
        if ((ends[c + q] >> 32) < own_hi_off) {  // else the upper end's thread moves its entry
          a.e_p[a.lower[c + q]] = e_p;
          a.activated[a.lower[c + q]] = 1;
        }
      }
    }
  };
  detail::run_chunks(b0, b1, gather_one, forces, scatter_one, yielded);
  if constexpr (Watch) t.max_bond_strain = std::max(t.max_bond_strain, watched);
}

// For every particle i of [a.own_lo, a.own_hi): f_i = the sum, in row
// order, of its bonds to partners below a.own_lo (the head of its row: the
// list cb, Bonds::cross), each computed by the vector pass (the operations
// of bond_rows, lane by lane), with the yield rule applied to the entry of
// this row; f_i = 0 when there are none. Run by each thread before its
// sweep. Without a.zero_f the range's forces are zero already where they
// must be (a folded start zeroes each block as it moves it, these rows'
// blocks first). The list is flat, in row order, so the pass gathers and scatters
// like the sweep (measured against walking the rows of the range:
// docs/performance.md).
template <BondLaw Law, bool Damped, bool Triclinic>
void bond_cross_list(const BondHalfArgs& a, const CrossBonds& cb, const Box& box) {
  constexpr PlasticRule Rule = Law::rule;
  const Law law(*a.model);
  Vec3* const f = a.f;
  if (a.zero_f)
    for (std::size_t i = a.own_lo; i < a.own_hi; ++i) f[i] = {0, 0, 0};
  const std::size_t nc = cb.size();
  if (nc == 0) return;
  const PeriodicImage<Triclinic> image(box);
  const Vec3* const x = a.x;
  const Vec3* const v = a.v;
  const std::uint64_t* const ends = cb.ends.data();
  const std::uint32_t* const entry = cb.entry.data();
  const double* const e_p = a.e_p;
  // e = x_i - x_j for the row's particle i and its partner j, as in the row
  auto gather_one = [&](BondChunk & g, std::size_t q, std::size_t b) __attribute__((always_inline)) {
    detail::gather_ends<Damped>(g, q, ends[b], x, v);
    g.e_p[q] = e_p[entry[b]];
  };
  double watched = 0.0;  // not watched here: the lower end's thread watches the bond
  auto forces = [&](BondChunk & ch, std::size_t c, std::size_t m) __attribute__((always_inline)) {
    return bond_chunk_forces<Law, Damped, Triclinic, false>(ch, m, cb.r0.data() + c, ch.e_p, image, law, a.damping,
                                                            watched);
  };
  // the row term is s d = -(s e), and f - (s e) = f + (s d) to the bit
  auto scatter_one = [&](const BondChunk& ch, std::size_t q, std::size_t c) __attribute__((always_inline)) {
    Vec3& fi = detail::at_offset(f, std::uint32_t(ends[c + q]));
    fi.x -= ch.fxy[2 * q];
    fi.y -= ch.fxy[2 * q + 1];
    fi.z -= ch.fz[q];
  };
  auto yielded = [&](const BondChunk& ch, std::size_t c, std::size_t m) {
    if constexpr (Rule == PlasticRule::clamp) {
      for (std::size_t q = 0; q < m; ++q) {
        if (!ch.flag[q]) continue;
        a.e_p[entry[c + q]] = ch.e_p_new[q];
        a.activated[entry[c + q]] = 1;
      }
    }
  };
  detail::run_chunks(0, nc, gather_one, forces, scatter_one, yielded);
}

}  // namespace gp
