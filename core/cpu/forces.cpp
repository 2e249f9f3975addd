#include "core/cpu/forces.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cfloat>
#include <stdexcept>
#include <vector>

#include "core/cpu/bond_half.hpp"
#include "core/cpu/thread_ranges.hpp"
#include "core/forces/row_pass.hpp"
#include "core/state/parallel.hpp"
#include "core/system/system.hpp"

namespace gp {

namespace {

using HalfKernel = void (*)(const BondHalfArgs&, const Box&, std::size_t, std::size_t, TallySums&);
// Index: the bond law (bond_laws.hpp) times 8, plus bits damped, triclinic,
// watch; null for a screened law, which walks full rows.
template <std::size_t I>
constexpr HalfKernel half_kernel_at() {
  using Law = BondLawAt<I / 8>;
  if constexpr (Law::rule == PlasticRule::screened) return nullptr;
  else return &bond_half_forces<Law, bool(I & 1), bool(I & 2), bool(I & 4)>;
}
template <std::size_t... I>
constexpr std::array<HalfKernel, sizeof...(I)> make_half_table(std::index_sequence<I...>) {
  return {half_kernel_at<I>()...};
}
constexpr auto half_table = make_half_table(std::make_index_sequence<8 * bond_law_count>{});
using CrossKernel = void (*)(const BondHalfArgs&, const CrossBonds&, const Box&);
// Index: the bond law times 4, plus bits damped, triclinic.
template <std::size_t I>
constexpr CrossKernel cross_kernel_at() {
  using Law = BondLawAt<I / 4>;
  if constexpr (Law::rule == PlasticRule::screened) return nullptr;
  else return &bond_cross_list<Law, bool(I & 1), bool(I & 2)>;
}
template <std::size_t... I>
constexpr std::array<CrossKernel, sizeof...(I)> make_cross_table(std::index_sequence<I...>) {
  return {cross_kernel_at<I>()...};
}
constexpr auto cross_table = make_cross_table(std::make_index_sequence<4 * bond_law_count>{});

}  // namespace

ForceTally cpu_forces(System& s, const ForceRequest& request) {
  const bool tally = request.tally;
  const BondPath path = request.path;
  KickPreview* const preview = request.preview;
  const FoldedStart* const start = request.start;
  NextStart* const next = request.next;
  Particles& p = s.particles;
  const Model& m = s.model;
  const Effects& fx = s.effects;
  const std::size_t n = p.size();
  const std::size_t nblocks = (n + force_block_size - 1) / force_block_size;

  const RowPass rows(s, tally);
  const bool watch = rows.watch;
  // Force calls that tally nothing compute each bond once (bond_half.hpp,
  // the same bits); the tallied ones, and a screened law (the cap r_eq),
  // walk full rows.
  HalfKernel half_kernel = nullptr;
  CrossKernel cross_kernel = nullptr;
  BondHalfArgs ha{};
  const BondHalfList& hl = s.bonds.half;
  if (rows.bond_kernel && !tally && path == BondPath::once && s.bonds.half_valid()) {
    const std::size_t law = bond_law_index(fx, m);
    half_kernel = half_table[8 * law | (fx.damping ? 1 : 0) | (s.box.orthogonal() ? 0 : 2) | (watch ? 4 : 0)];
    cross_kernel = cross_table[4 * law | (fx.damping ? 1 : 0) | (s.box.orthogonal() ? 0 : 2)];
    ha = {p.x.data(),
          p.v.data(),
          hl.first.data(),
          hl.ends.data(),
          hl.upper.data(),
          hl.lower.data(),
          hl.r0.data(),
          s.bonds.e_p.data(),
          s.bonds.half.e_p.data(),
          s.bonds.activated.data(),
          p.f.data(),
          0,
          0,
          false,
          &s.model,
          PairDamping{m.gamma}};
  }
  const bool summed = tally || watch;
  // one exact sum per thread: merged in any order, the same totals
  std::vector<TallySums> sums(summed ? std::size_t(omp_get_max_threads()) : 0);
  auto finish_range = [&](std::size_t i0, std::size_t i1, TallySums& t) { rows.finish(i0, i1, t); };
  // The preview of the second half kick over particles [i0, i1), whose
  // forces are complete: `over` set when some |w|^2, w = v + half f, is
  // not within the limit (or not finite). First from the components alone,
  // a pass the vectoriser runs over the block's doubles as one array: if
  // every |w_k| <= c, with c = sqrt(limit / 3) (1 - 1e-12), then every
  // |w|^2 as the kick rounds it is at most 3 c^2 (1 + 4 eps) < limit. A
  // block that does not pass (none in a sound run: c is 0.58 d/tau at the
  // paper's dt) is judged exactly, with the kick's own expression, so the
  // verdict is always the exact one. With `next`, the exact pass over every
  // particle, which also gives |w + half f|^2.
  const double half = preview ? preview->half : 0.0;
  const double limit = preview ? preview->v2_limit : 0.0;
  const double component_limit = std::sqrt(limit / 3.0) * (1.0 - 1e-12);
  auto preview_range = [&](std::size_t i0, std::size_t i1, int& over, double& v2_next) {
    int bad = over;
    if (preview->next) {
      double m_next = v2_next;
#pragma omp simd reduction(max : m_next) reduction(| : bad)
      for (std::size_t i = i0; i < i1; ++i) {
        const Vec3 w = p.v[i] + half * p.f[i];
        bad |= !(norm2(w) <= limit);
        m_next = std::max(m_next, norm2(w + half * p.f[i]));
      }
      v2_next = m_next;
      over = bad;
      return;
    }
    const double* const v = reinterpret_cast<const double*>(p.v.data() + i0);
    const double* const f = reinterpret_cast<const double*>(p.f.data() + i0);
    const std::size_t m = 3 * (i1 - i0);
    const double h = half, c = component_limit;
    int beyond = 0;
#pragma omp simd reduction(| : beyond)
    for (std::size_t k = 0; k < m; ++k) beyond |= !(std::fabs(v[k] + h * f[k]) <= c);
    if (beyond)
      for (std::size_t i = i0; i < i1; ++i) bad |= !(norm2(p.v[i] + half * p.f[i]) <= limit);
    over = bad;
  };
  double preview_next = 0.0;
  int preview_over = 0;
  // A folded start moves block c's particles and starts their forces from
  // zero (the sweep adds to them from then on).
  auto move_block = [&](std::size_t c) {
    const std::size_t i0 = c * force_block_size, i1 = std::min(n, i0 + force_block_size);
    start->apply(start->context, i0, i1);
    zero_rows(p.f.data(), i0, i1);
  };
  // The threads' ranges of the bond pass, planned before the region and
  // rebalanced after it from the times the threads took.
  ThreadRanges& ranges = thread_ranges(s);
  const std::size_t planned = n >= parallel_min_particles ? std::size_t(omp_get_max_threads()) : 1;
  std::vector<double> thread_seconds;
  if (next) {
    next->made = false;
    next->v2_max = 0.0;
    if (next->verdict && !preview) throw std::logic_error("cpu_forces: a next start after the verdict needs a preview");
  }
  const bool make_next = next && half_kernel;
  if (half_kernel) {
    plan_ranges(ranges, hl, n, nblocks, planned);
    thread_seconds.assign(planned, 0.0);
    if (start || make_next) plan_readers(ranges.readers, s, n, nblocks);
  }
  // each thread's preview verdict, for a next start that waits for it
  std::vector<int> over_of(make_next && next->verdict ? std::size_t(omp_get_max_threads()) : 0, 0);
  double next_v2 = 0.0;
  int next_made = 0;
#pragma omp parallel if (n >= parallel_min_particles) reduction(max                      \
                                                                : preview_next, next_v2) \
    reduction(|                                                                          \
              : preview_over, next_made)
  {
    static thread_local TallySums scratch;  // untallied and unwatched: nothing is added to it
    TallySums& tb = summed ? sums[std::size_t(omp_get_thread_num())] : scratch;
    if (half_kernel) {
      // Each thread sweeps a contiguous range of blocks, adding each bond's
      // force to both ends as it goes (bond_half.hpp), after the bonds to
      // partners below its range (bond_cross_list). A block's contacts,
      // wall and drag follow its sweep: its particles are complete then.
      const std::size_t nt = std::size_t(omp_get_num_threads()), t = std::size_t(omp_get_thread_num());
      const double t0 = omp_get_wtime();
      std::size_t lo, hi;
      if (ranges.bounds.size() == nt + 1) {
        lo = ranges.bounds[t];
        hi = ranges.bounds[t + 1];
      } else {  // the thread count is not the one planned for: equal bonds
        lo = bond_split(hl, n, nblocks, double(t) / double(nt));
        hi = bond_split(hl, n, nblocks, double(t + 1) / double(nt));
      }
      BondHalfArgs my = ha;
      my.own_lo = std::min(n, lo * force_block_size);
      my.own_hi = std::min(n, hi * force_block_size);
      my.all_own = my.own_hi == n;
      // A folded start: the blocks another thread touches move first, then
      // each other block just before the first of this thread's blocks to
      // touch it (its first reader, which is at or before it).
      std::vector<std::pair<std::uint32_t, std::uint32_t>> later;  // (first reader, block)
      double seconds = 0.0;
      if (start) {
        const ThreadRanges::Readers& rd = ranges.readers;
        later.reserve(hi - lo);
        for (std::size_t c = lo; c < hi; ++c) {
          if (rd.first[c] < lo || rd.last[c] >= hi) move_block(c);
          else later.emplace_back(rd.first[c], std::uint32_t(c));
        }
        std::sort(later.begin(), later.end());
        my.zero_f = false;
        seconds = omp_get_wtime() - t0;
#pragma omp barrier
      }
      const double t1 = omp_get_wtime();
      if (t < ranges.cross.size()) {
        cross_kernel(my, ranges.cross_bonds(t, s.bonds, my.own_lo, my.own_hi), s.box);
      } else {  // more threads than planned for (omp_get_max_threads is the bound): not kept
        cross_kernel(my, s.bonds.cross(my.own_lo, my.own_hi), s.box);
      }
      std::size_t pending = 0;  // the next of `later`
      for (std::size_t b = lo; b < hi; ++b) {
        for (; pending < later.size() && later[pending].first == b; ++pending) move_block(later[pending].second);
        const std::size_t i0 = b * force_block_size;
        const std::size_t i1 = std::min(n, i0 + force_block_size);
        half_kernel(my, s.box, i0, i1, tb);
        finish_range(i0, i1, tb);
        if (preview) preview_range(i0, i1, preview_over, preview_next);
      }
      // the time of its own work, not of the wait at the barrier
      if (ranges.bounds.size() == nt + 1) thread_seconds[t] = seconds + (omp_get_wtime() - t1);
      if (make_next) {
        // the next start (NextStart): blocks no other thread reads now,
        // the others after the barrier; all after it when it waits for the
        // verdict, and none unless every thread's preview is sound
        const ThreadRanges::Readers& rd = ranges.readers;
        auto alone = [&](std::size_t c) { return rd.first[c] >= lo && rd.last[c] < hi; };
        auto move = [&](std::size_t c) {
          const std::size_t i0 = c * force_block_size;
          next_v2 = std::max(next_v2, next->apply(next->context, i0, std::min(n, i0 + force_block_size)));
        };
        bool sound = true;
        if (next->verdict) {
          over_of[t] = preview_over;
#pragma omp barrier
          for (std::size_t k = 0; k < nt; ++k) sound = sound && over_of[k] == 0;
          if (sound)
            for (std::size_t c = lo; c < hi; ++c) move(c);
        } else {
          for (std::size_t c = lo; c < hi; ++c)
            if (alone(c)) move(c);
#pragma omp barrier
          for (std::size_t c = lo; c < hi; ++c)
            if (!alone(c)) move(c);
        }
        next_made = sound ? 1 : 0;
      }
    } else {
      if (start) {  // the start as a pass of its own: the rows read partners anywhere
#pragma omp for schedule(static)
        for (std::size_t b = 0; b < nblocks; ++b) {
          const std::size_t i0 = b * force_block_size;
          start->apply(start->context, i0, std::min(n, i0 + force_block_size));
        }
      }
#pragma omp for schedule(static)
      for (std::size_t b = 0; b < nblocks; ++b) {
        const std::size_t i0 = b * force_block_size;
        const std::size_t i1 = std::min(n, i0 + force_block_size);
        rows.bonds(i0, i1, tb);  // bonds assign the force, everything after adds to it
        finish_range(i0, i1, tb);
        if (preview) preview_range(i0, i1, preview_over, preview_next);
      }
    }
  }
  if (half_kernel && planned > 1) rebalance_ranges(ranges, hl, n, nblocks, thread_seconds);
  if (preview) {
    preview->sound = preview_over == 0;
    preview->v2_next = preview_next;
  }
  if (make_next) {
    next->made = next_made != 0;
    next->v2_max = next_v2;
  }
  if (!summed) return ForceTally{};
  for (std::size_t k = 1; k < sums.size(); ++k) sums[0].merge(sums[k]);
  const ForceTally sum = sums[0].value();
  if (watch) s.watched_bond_strain = std::max(s.watched_bond_strain, sum.max_bond_strain);
  return tally ? sum : ForceTally{};
}

}  // namespace gp
