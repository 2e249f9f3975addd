#include "core/cpu/thread_ranges.hpp"

#include <algorithm>

#include "core/state/parallel.hpp"
#include "core/system/system.hpp"

namespace gp {

ThreadRanges& thread_ranges(System& s) { return s.scratch.get<ThreadRanges>(); }

const ThreadRanges& thread_ranges(const System& s) {
  static const ThreadRanges none;
  const ThreadRanges* r = s.scratch.find<ThreadRanges>();
  return r ? *r : none;
}

std::pair<std::size_t, std::size_t> ThreadRanges::particles(std::size_t n, std::size_t t, std::size_t nt) const {
  const std::size_t blocks = (n + force_block_size - 1) / force_block_size;
  if (bounds.size() == nt + 1 && nblocks == blocks && bounds.front() == 0 && bounds.back() == blocks)
    return {std::min(n, bounds[t] * force_block_size), std::min(n, bounds[t + 1] * force_block_size)};
  return {n * t / nt, n * (t + 1) / nt};
}

const CrossBonds& ThreadRanges::cross_bonds(std::size_t t, const Bonds& b, std::size_t lo, std::size_t hi) {
  std::vector<CrossBonds>& kept = cross.at(t);
  for (std::size_t k = 0; k < kept.size(); ++k)
    if (kept[k].lo == lo && kept[k].hi == hi && kept[k].generation == b.half.generation) {
      // most recently used first
      std::rotate(kept.begin(), kept.begin() + std::ptrdiff_t(k), kept.begin() + std::ptrdiff_t(k) + 1);
      return kept.front();
    }
  if (kept.size() == cross_kept) kept.pop_back();
  kept.insert(kept.begin(), b.cross(lo, hi));
  return kept.front();
}

std::size_t bond_split(const BondHalfList& hl, std::size_t n, std::size_t nblocks, double w) {
  if (w <= 0.0) return 0;
  if (w >= 1.0) return nblocks;
  const double target = w * double(hl.first[n]);
  std::size_t b = 0, e = nblocks;
  while (b < e) {
    const std::size_t mid = (b + e) / 2;
    if (double(hl.first[mid * force_block_size]) < target) b = mid + 1;
    else e = mid;
  }
  return b;
}

// Bounds from the threads' rates: thread t gets a share of the bonds in
// proportion to its rate (equal shares before any rate is measured), and at
// least one block while there are enough.
void bounds_from_rates(ThreadRanges& r, const BondHalfList& hl, std::size_t n, std::size_t nblocks) {
  const std::size_t nt = r.rate.size();
  double total = 0.0;
  for (double x : r.rate) total += x;
  r.bounds.assign(nt + 1, 0);
  double cum = 0.0;
  for (std::size_t t = 0; t < nt; ++t) {
    cum += total > 0.0 ? r.rate[t] : 1.0;
    std::size_t b = t + 1 == nt ? nblocks : bond_split(hl, n, nblocks, cum / (total > 0.0 ? total : double(nt)));
    if (nblocks >= nt) b = std::clamp(b, r.bounds[t] + 1, nblocks - (nt - t - 1));
    r.bounds[t + 1] = b;
  }
}

void plan_ranges(ThreadRanges& r, const BondHalfList& hl, std::size_t n, std::size_t nblocks, std::size_t nt) {
  if (r.cross.size() < nt) r.cross.resize(nt);
  if (r.bounds.size() == nt + 1 && r.nblocks == nblocks && r.rate.size() == nt) return;
  r.rate.assign(nt, 0.0);
  r.nblocks = nblocks;
  bounds_from_rates(r, hl, n, nblocks);
}

// The threads seldom run equally fast: the bonds to partners below a range
// cost more than the rest (their lines come from another core), and on a
// shared machine one core is often slower than the other for seconds at a
// time. Each call measures each thread's bonds per second, smooths it over
// about five calls and splits the next call's bonds in proportion. Which
// thread computes what never changes a bit of the result.
void rebalance_ranges(ThreadRanges& r, const BondHalfList& hl, std::size_t n, std::size_t nblocks,
                      const std::vector<double>& seconds) {
  const std::size_t nt = r.rate.size();
  if (seconds.size() != nt || r.bounds.size() != nt + 1) return;
  for (std::size_t t = 0; t < nt; ++t) {
    const std::size_t b0 = r.bounds[t], b1 = r.bounds[t + 1];
    if (b1 <= b0 || seconds[t] <= 0.0) return;  // a thread without work tells nothing
    const double bonds = double(hl.first[std::min(n, b1 * force_block_size)] - hl.first[b0 * force_block_size]);
    if (bonds <= 0.0) return;
    const double rate = bonds / seconds[t];
    r.rate[t] = r.rate[t] > 0.0 ? 0.8 * r.rate[t] + 0.2 * rate : rate;
  }
  bounds_from_rates(r, hl, n, nblocks);
}

// The readers of each block (ThreadRanges::Readers). Bond (i, j),
// i < j, is computed in the sweep of i's block, which reads j and adds to
// its force, and, when j's block is another thread's, also in that thread's
// cross pass, which reads i: so i's block reads j's, and j's is taken to
// read i's (which matters only when the two are different threads'). A
// contact entry of particle i reads its partner. Remade when the bonds'
// derivation or the contact list changes: a pass over the bonds and the
// contact entries, a fraction of a force call.
void plan_readers(ThreadRanges::Readers& r, const System& s, std::size_t n, std::size_t nblocks) {
  const std::uint64_t bonds = s.bonds.half.generation;
  const std::uint64_t contacts = s.effects.contacts ? s.contacts.generation : 0;
  if (r.n == n && r.bonds == bonds && r.contacts == contacts && r.first.size() == nblocks) return;
  r.first.resize(nblocks);
  r.last.resize(nblocks);
  for (std::size_t b = 0; b < nblocks; ++b) r.first[b] = r.last[b] = std::uint32_t(b);
  constexpr std::uint64_t block_bytes = force_block_size * BondHalfList::record;
  for (const std::uint64_t e : s.bonds.half.ends) {
    const auto bi = std::uint32_t((e & 0xffffffffu) / block_bytes), bj = std::uint32_t((e >> 32) / block_bytes);
    r.first[bj] = std::min(r.first[bj], bi);
    r.last[bi] = std::max(r.last[bi], bj);
  }
  if (s.effects.contacts) {
    const ContactList& c = s.contacts;
    for (std::size_t i = 0; i < n; ++i) {
      const auto bi = std::uint32_t(i / force_block_size);
      for (std::uint32_t k = c.offset[i]; k < c.offset[i + 1]; ++k) {
        const auto bj = std::uint32_t(c.entries[k].j / force_block_size);
        r.first[bj] = std::min(r.first[bj], bi);
        r.last[bj] = std::max(r.last[bj], bi);
      }
    }
  }
  r.n = n;
  r.bonds = bonds;
  r.contacts = contacts;
}

}  // namespace gp
