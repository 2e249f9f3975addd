#pragma once
// Bonds and their plastic history, stored per particle (compressed rows).
//
// Every bond (i, j) appears twice, once in the row of i and once in the row
// of j, each copy with its own built length r0 and plastic strain e_p. Both
// copies see the same |r| (the minimum image is antisymmetric) and so evolve
// identically; in exchange each particle sums its own forces in a fixed order,
// which makes the result independent of the number of threads, and the
// kernel reads rows front to back. Arrays parallel to `partner` hold the
// history: the checkpoint of the bonds is exactly these arrays (one copy each).
#include <cstdint>
#include <utility>
#include <vector>

namespace gp {

struct BondPair {
  std::uint32_t i, j;  // local particle indices
  double r0;           // built length, units of d
  double e_p = 0.0;    // plastic strain, r_eq = (1 + e_p) r0
  bool activated = false;
};

// Each bond once, derived from the rows (never checkpointed): the copy in the
// row of its lower-index end i ("upper" entry, partner j > i), in row order.
// The force loop computes each bond's force once from it and adds it to
// both ends in an order that is every particle's row order, the same bits
// as computing every entry (see core/cpu/bond_half.hpp).
struct BondHalfList {
  // Both ends i < j of bond b as byte offsets into an array of Vec3, i * 24
  // in the low 32 bits and j * 24 in the high: the bond pass loads both
  // with one load and addresses x, v and f with no index arithmetic. Limits
  // a system to max_particles.
  std::vector<std::uint64_t> ends;
  static constexpr std::size_t record = 24;  // sizeof(Vec3)
  static constexpr std::size_t max_particles = (std::size_t(1) << 32) / record;
  static std::uint64_t encode(std::uint32_t i, std::uint32_t j) {
    return std::uint64_t(i) * record | (std::uint64_t(j) * record) << 32;
  }
  std::size_t size() const { return ends.size(); }
  std::uint32_t lower_end(std::size_t b) const { return std::uint32_t(ends[b] & 0xffffffffu) / record; }
  std::uint32_t upper_end(std::size_t b) const { return std::uint32_t(ends[b] >> 32) / record; }
  std::vector<std::uint32_t> upper;  // entry of b in the row of i
  std::vector<std::uint32_t> lower;  // entry of b in the row of j
  std::vector<double> r0;            // built length of b (a copy: r0 never changes after from_pairs)
  std::vector<double> e_p;           // plastic strain of b: a copy of its two entries', which every
                                     // kernel that moves them keeps equal (System::check verifies)
  std::vector<std::uint32_t> first;  // bonds of particle i's upper entries: [first[i], first[i+1])
  std::vector<std::uint32_t> split;  // first upper entry of each row (entries before it have partner < i)
  std::vector<std::uint32_t> slot;   // bond of each entry
  // Which derivation this is: every derive_half takes a new number (copies
  // of the same rows share it), so what was derived from the rows can be
  // kept and reused while it matches (CrossBonds).
  std::uint64_t generation = 0;
};

// The entries of the rows of particles [lo, hi) whose partner lies below lo
// (the head of each such row: rows are sorted by partner), in row order: the
// bonds that a thread owning [lo, hi) sums into its particles before its
// sweep (bond_cross_list, core/cpu/bond_half.hpp). A flat list, so that
// the pass over them gathers like the sweep instead of walking rows.
struct CrossBonds {
  std::size_t lo = 0, hi = 0;
  std::uint64_t generation = 0;      // BondHalfList::generation of the rows it was made from
  std::vector<std::uint64_t> ends;   // row particle i (low 32 bits) and partner j (high), as in BondHalfList::ends
  std::vector<double> r0;            // built length of each entry (a copy)
  std::vector<std::uint32_t> entry;  // the entry in the rows (Bonds::e_p, activated)
  std::size_t size() const { return ends.size(); }
};

struct Bonds {
  std::vector<std::uint32_t> offset;    // row k is [offset[k], offset[k+1])
  std::vector<std::uint32_t> partner;   // other particle of each entry
  std::vector<double> r0;               // built length of each entry
  std::vector<double> e_p;              // plastic strain of each entry
  std::vector<std::uint8_t> activated;  // 1 once e_p has ever moved
  BondHalfList half;                    // derived by from_pairs

  std::size_t count() const { return partner.size() / 2; }
  bool empty() const { return partner.empty(); }
  std::size_t row_begin(std::size_t i) const { return offset[i]; }
  std::size_t row_end(std::size_t i) const { return offset[i + 1]; }

  // Builds rows for n particles from a list of distinct pairs (i != j);
  // rows are sorted by partner index.
  static Bonds from_pairs(std::size_t n, const std::vector<BondPair>& pairs);
  // (Re)derives `half` from the rows.
  void derive_half();
  // Each bond once, with i < j, in row order.
  std::vector<BondPair> pairs() const;
  // Bonds are renumbered after particles are permuted (new k = old order[k]).
  void permute(const std::vector<std::size_t>& order);
  // The cross bonds of particles [lo, hi) (CrossBonds); needs `half`.
  CrossBonds cross(std::size_t lo, std::size_t hi) const;
  // Number of bonds whose plastic strain has ever moved.
  std::size_t count_activated() const;
  bool bonded(std::size_t i, std::size_t j) const;
  // True when `half` was derived from these rows (from_pairs keeps it so).
  bool half_valid() const {
    return half.slot.size() == partner.size() && half.first.size() == offset.size() && half.e_p.size() == count() &&
           half.ends.size() == count();
  }
};

}  // namespace gp
