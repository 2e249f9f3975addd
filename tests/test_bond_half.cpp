// Computing each bond once (core/cpu/bond_half.hpp, every force call
// that tallies nothing) gives the bits of walking every row with each bond
// twice (core/forces/bond_loop.hpp, BondPath::rows and the tallied calls): forces, plastic
// strains, activation flags and the watched strain, on a compressed solid
// whose bonds yield, in orthogonal and tilted boxes, on 1 and 2 threads
// with the bonds split between them in any proportion.
#include <catch2/catch.hpp>

#include <omp.h>

#include "core/backend/backend.hpp"
#include "core/cpu/forces.hpp"
#include "core/cpu/thread_ranges.hpp"
#include "core/integrate/deformation.hpp"
#include "scenes.hpp"

using namespace gp;
using namespace gp::test;

namespace {

// 6000 particles (above parallel_min_particles, so 2 threads split the
// blocks), bonded within 1.2 d, then squeezed by 8% per edge (and tilted if
// asked) so that many bonds pass eps_p = 0.05 in the force call.
System squeezed_solid(bool tilted) {
  System s = random_gas(6000, Box::cube(17.5), 7);
  bond_all_within(s, 1.2);
  s.sort_spatially();
  random_velocities(s, 0.1, 8);
  s.model.eps_p = 0.05;
  Box to = s.box;
  to.lx *= 0.92;
  to.ly *= 0.92;
  to.lz *= 0.92;
  if (tilted) {
    to.xy = 0.2 * to.lx;
    to.xz = -0.1 * to.lx;
    to.yz = 0.15 * to.ly;
  }
  remap_affine(s, s.box, to);
  s.box = to;
  s.contacts.cutoff = s.model.d;
  s.contacts.build(s.particles, &s.bonds, s.box);
  return s;
}

std::size_t count_moved(const System& before, const System& after) {
  std::size_t c = 0;
  for (std::size_t k = 0; k < before.bonds.e_p.size(); ++k) c += before.bonds.e_p[k] != after.bonds.e_p[k];
  return c;
}

void check_same_bits(const Effects& fx, bool tilted, bool expect_yield) {
  System base = squeezed_solid(tilted);
  base.effects = fx;
  base.watch_bond_strain = true;
  REQUIRE(base.bonds.half_valid());
  const int saved = omp_get_max_threads();
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    System once = base, rows = base;
    // two calls each, the second from the first's plastic strains
    for (int call = 0; call < 2; ++call) {
      compute_forces(once, false);                // each bond once
      cpu_forces(rows, {false, BondPath::rows});  // every row
    }
    REQUIRE(once.particles.f == rows.particles.f);
    REQUIRE(once.bonds.e_p == rows.bonds.e_p);
    REQUIRE(once.bonds.activated == rows.bonds.activated);
    REQUIRE(once.watched_bond_strain == rows.watched_bond_strain);
    // both paths keep the half list's copy of e_p equal to the entries'
    REQUIRE(once.bonds.half.e_p == rows.bonds.half.e_p);
    REQUIRE_NOTHROW(once.check());
    REQUIRE_NOTHROW(rows.check());
    // not vacuous: the squeeze made bonds yield (or none, without plasticity)
    if (expect_yield) REQUIRE(count_moved(base, once) > 1000);
    else REQUIRE(count_moved(base, once) == 0);
    // whatever the split of the bonds between the threads (the force call
    // moves it towards equal times; here it is forced, lopsided or even)
    if (threads == 2) {
      const std::size_t nb = (base.size() + force_block_size - 1) / force_block_size;
      for (std::size_t cut : {std::size_t(1), nb / 3, nb / 2, nb - 1}) {
        System split = base;
        for (int call = 0; call < 2; ++call) {
          thread_ranges(split).bounds = {0, cut, nb};
          thread_ranges(split).rate = {1.0, 1.0};
          thread_ranges(split).nblocks = nb;
          compute_forces(split, false);
        }
        REQUIRE(split.particles.f == rows.particles.f);
        REQUIRE(split.bonds.e_p == rows.bonds.e_p);
        REQUIRE(split.bonds.activated == rows.bonds.activated);
        REQUIRE(split.bonds.half.e_p == rows.bonds.half.e_p);
        REQUIRE(split.watched_bond_strain == rows.watched_bond_strain);
      }
    }
    // and the tallied calls, which always walk rows, see the same state
    System tallied = base;
    for (int call = 0; call < 2; ++call) compute_forces(tallied, true);
    REQUIRE(tallied.particles.f == once.particles.f);
    REQUIRE(tallied.bonds.e_p == once.bonds.e_p);
  }
  omp_set_num_threads(saved);
}

}  // namespace

TEST_CASE("Each bond computed once gives the bits of every row - the full model with yielding bonds",
          "[forces][threads]") {
  check_same_bits(Effects::paper(), false, true);
}

TEST_CASE("Each bond computed once gives the bits of every row - in a tilted box", "[forces][threads]") {
  check_same_bits(Effects::paper(), true, true);
}

TEST_CASE("Each bond computed once gives the bits of every row - elastic undamped bonds", "[forces][threads]") {
  Effects fx{};
  fx.bonds = true;
  check_same_bits(fx, false, false);
}

TEST_CASE("The half list holds every bond once with both of its entries", "[forces]") {
  const System s = squeezed_solid(false);
  const Bonds& b = s.bonds;
  const BondHalfList& h = b.half;
  REQUIRE(h.size() == b.count());
  for (std::size_t q = 0; q < h.size(); ++q) {
    const std::uint32_t i = h.lower_end(q), j = h.upper_end(q);
    REQUIRE(i < j);
    // the upper entry lies in the row of i and names j, the lower in the row of j and names i
    REQUIRE(b.offset[i] <= h.upper[q]);
    REQUIRE(h.upper[q] < b.offset[i + 1]);
    REQUIRE(b.offset[j] <= h.lower[q]);
    REQUIRE(h.lower[q] < b.offset[j + 1]);
    REQUIRE(b.partner[h.upper[q]] == j);
    REQUIRE(b.partner[h.lower[q]] == i);
    REQUIRE(h.slot[h.upper[q]] == q);
    REQUIRE(h.slot[h.lower[q]] == q);
    REQUIRE(h.r0[q] == b.r0[h.upper[q]]);
    REQUIRE(h.e_p[q] == b.e_p[h.upper[q]]);
    // both ends as byte offsets of their Vec3 records
    REQUIRE(h.ends[q] % (std::uint64_t(1) << 32) == i * sizeof(Vec3));
    REQUIRE(h.ends[q] >> 32 == j * sizeof(Vec3));
  }
  for (std::size_t i = 0; i + 1 < b.offset.size(); ++i) {
    REQUIRE(h.first[i + 1] - h.first[i] == b.offset[i + 1] - h.split[i]);
    for (std::size_t k = b.offset[i]; k < b.offset[i + 1]; ++k) REQUIRE((b.partner[k] < i) == (k < h.split[i]));
  }
}

TEST_CASE("The cap r_eq walks rows and keeps the half list's copy of e_p", "[forces]") {
  System s = squeezed_solid(false);
  s.effects = Effects::paper();
  s.model.cap = PlasticCap::r_eq;
  const System before = s;
  for (int call = 0; call < 2; ++call) compute_forces(s, false);
  REQUIRE(count_moved(before, s) > 1000);
  REQUIRE_NOTHROW(s.check());
}

TEST_CASE("The threads' particle ranges cover every particle once - planned or stale", "[forces][threads]") {
  ThreadRanges r;
  const std::size_t n = 5 * force_block_size + 17, nb = 6;
  auto covered = [&](std::size_t nt) {
    std::size_t next = 0;
    for (std::size_t t = 0; t < nt; ++t) {
      const auto [i0, i1] = r.particles(n, t, nt);
      if (i0 != next || i1 < i0) return false;
      next = i1;
    }
    return next == n;
  };
  // planned for these particles: thread t takes its blocks
  r.bounds = {0, 1, nb};
  r.nblocks = nb;
  REQUIRE(covered(2));
  REQUIRE(r.particles(n, 0, 2) == std::pair<std::size_t, std::size_t>{0, force_block_size});
  REQUIRE(r.particles(n, 1, 2) == std::pair<std::size_t, std::size_t>{force_block_size, n});
  // planned for another thread count, or for fewer particles: equal shares
  REQUIRE(covered(1));
  REQUIRE(covered(3));
  REQUIRE(r.particles(n, 0, 3).second == n / 3);
  r.nblocks = nb - 1;
  r.bounds = {0, 1, nb - 1};
  REQUIRE(covered(2));
  REQUIRE(r.particles(n, 0, 2).second == n / 2);
}

TEST_CASE("A range's cross bonds are the heads of its rows below it - in row order", "[forces]") {
  const System s = squeezed_solid(false);
  const Bonds& b = s.bonds;
  const std::size_t n = s.size();
  for (const auto& [lo, hi] : {std::pair<std::size_t, std::size_t>{0, n}, {n / 3, n}, {n / 2, 3 * n / 4}, {n - 1, n}}) {
    const CrossBonds c = b.cross(lo, hi);
    REQUIRE(c.lo == lo);
    REQUIRE(c.hi == hi);
    REQUIRE(c.generation == b.half.generation);
    REQUIRE(c.ends.size() == c.r0.size());
    REQUIRE(c.entry.size() == c.r0.size());
    std::size_t q = 0;
    for (std::size_t i = lo; i < hi; ++i)
      for (std::size_t k = b.offset[i]; k < b.offset[i + 1]; ++k) {
        if (b.partner[k] >= lo) continue;
        REQUIRE(q < c.size());
        REQUIRE(c.entry[q] == k);
        REQUIRE(c.ends[q] == BondHalfList::encode(std::uint32_t(i), b.partner[k]));
        REQUIRE(c.r0[q] == b.r0[k]);
        ++q;
      }
    REQUIRE(q == c.size());
    if (lo > 0 && hi > lo + 1) REQUIRE(c.size() > 100);  // not vacuous: a cut through the solid
  }
}

TEST_CASE("A thread's kept cross bonds serve only the range and the rows they were made for", "[forces][threads]") {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(2);
  // elastic bonds: the state does not move between calls, so every call
  // must give the forces of walking every row
  System base = squeezed_solid(false);
  base.effects = Effects{};
  base.effects.bonds = true;
  base.effects.damping = true;
  System rows = base;
  cpu_forces(rows, {false, BondPath::rows});
  const std::size_t nb = (base.size() + force_block_size - 1) / force_block_size;
  auto split_at = [&](System& s, std::size_t cut) {
    thread_ranges(s).bounds = {0, cut, nb};
    thread_ranges(s).rate = {1.0, 1.0};
    thread_ranges(s).nblocks = nb;
    compute_forces(s, false);
  };
  // more cuts than a thread keeps lists for, twice over: made, kept,
  // dropped and made again
  System s = base;
  for (int pass = 0; pass < 2; ++pass)
    for (std::size_t cut : {nb / 2, std::size_t(1), nb / 3, nb - 1, 2 * nb / 3, nb / 2, nb / 4}) {
      split_at(s, cut);
      REQUIRE(s.particles.f == rows.particles.f);
    }
  REQUIRE(thread_ranges(s).cross.size() == 2);
  REQUIRE(thread_ranges(s).cross[1].size() == ThreadRanges::cross_kept);
  // other bonds on the same particles: the kept lists are not theirs
  std::vector<BondPair> fewer;
  for (const BondPair& p : base.bonds.pairs())
    if ((p.i + p.j) % 3 != 0) fewer.push_back(p);
  s.bonds = Bonds::from_pairs(s.size(), fewer);
  s.contacts.build(s.particles, &s.bonds, s.box);
  System fresh_rows = s;
  cpu_forces(fresh_rows, {false, BondPath::rows});
  split_at(s, nb / 2);
  REQUIRE(s.particles.f == fresh_rows.particles.f);
  REQUIRE(s.particles.f != rows.particles.f);
  omp_set_num_threads(saved);
}
