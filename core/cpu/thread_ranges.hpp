#pragma once
// How the threads of the CPU layer's force call split the bond pass
// (core/cpu/forces.cpp), moved towards equal times call by call, the
// cross bonds of each thread's range and the readers of each block. Kept
// with the system (System::scratch); not state: the result does not
// depend on it.
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/state/bonds.hpp"

namespace gp {

struct System;

struct ThreadRanges {
  std::vector<std::size_t> bounds;  // thread t sweeps blocks [bounds[t], bounds[t + 1])
  std::vector<double> rate;         // bonds per second of each thread, smoothed
  std::size_t nblocks = 0;
  // The cross bonds of each thread's range (Bonds::cross), the last few
  // each thread used: the ranges move between a few bounds as the
  // threads' speeds change.
  std::vector<std::vector<CrossBonds>> cross;
  static constexpr std::size_t cross_kept = 4;
  // The cross bonds of [lo, hi) for thread t: a kept list made from these
  // rows, else made now (replacing the one used longest ago). Threads
  // call it for their own t at once (cross holds a slot for each).
  const CrossBonds& cross_bonds(std::size_t t, const Bonds& b, std::size_t lo, std::size_t hi);
  // The particles [first, second) of thread t of nt: its blocks when the
  // bounds were planned for nt threads and these n particles, else an
  // equal share.
  std::pair<std::size_t, std::size_t> particles(std::size_t n, std::size_t t, std::size_t nt) const;
  // For a step's start folded into the force call (FoldedStart): for each
  // block c, the lowest and the highest block whose sweep or contacts read
  // a particle of c or add to its force (c itself among them), over the
  // bonds of the half list and the contact list these generations name.
  struct Readers {
    std::vector<std::uint32_t> first, last;
    std::uint64_t bonds = 0, contacts = 0;  // BondHalfList::generation, ContactList::generation (0: none)
    std::size_t n = 0;
  } readers;
};

// The thread ranges kept with s, made on first use (not inside a parallel
// region); the const one is empty where none were made.
ThreadRanges& thread_ranges(System& s);
const ThreadRanges& thread_ranges(const System& s);

// The first block at or past the fraction w of all bonds (BondHalfList::first).
std::size_t bond_split(const BondHalfList& hl, std::size_t n, std::size_t nblocks, double w);
// Ranges for nt threads over nblocks blocks, unless planned for them already.
void plan_ranges(ThreadRanges& r, const BondHalfList& hl, std::size_t n, std::size_t nblocks, std::size_t nt);
// The next call's ranges from this call's times of each thread.
void rebalance_ranges(ThreadRanges& r, const BondHalfList& hl, std::size_t n, std::size_t nblocks,
                      const std::vector<double>& seconds);
// The readers of each block, unless made for these bonds and contacts already.
void plan_readers(ThreadRanges::Readers& r, const System& s, std::size_t n, std::size_t nblocks);

}  // namespace gp
