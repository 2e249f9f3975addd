#pragma once
// Candidate contacts: for every particle, the non-bonded particles (with the
// periodic image they are seen through) within d + skin at the last build.
//
// Cell list in fractional coordinates, so any triclinic, flat or strongly
// compressed box works: a cell is at least d + skin wide normal to its faces
// and the stencil reaches as many cells (and periodic images, also of the
// particle itself) as that distance needs. Rows are sorted by (partner,
// image), so the force sum over a row has one order whatever the thread
// count and whenever the list was built.
//
// The list is rebuilt only when it may have become incomplete: twice the
// largest displacement since the build (measured in the current box) plus
// the affine change of a (d + skin)-long separation exceeds the skin.
#include <array>
#include <cstdint>
#include <vector>

#include "core/state/box.hpp"
#include "core/state/vec3.hpp"

namespace gp {

struct Particles;
struct Bonds;

struct ContactEntry {
  std::uint32_t j;
  std::int8_t ix, iy, iz;  // periodic image of j: x_j + h (ix, iy, iz)
  std::int8_t pad = 0;
  friend bool operator==(const ContactEntry&, const ContactEntry&) = default;
};

class ContactList {
 public:
  double cutoff = 1.0;  // contact range d
  double skin = 0.3;    // units of d

  std::vector<std::uint32_t> offset;
  std::vector<ContactEntry> entries;
  std::uint64_t builds = 0;
  double build_seconds = 0.0;  // wall time spent building, for the benchmarks

  bool valid() const { return !offset.empty(); }
  // Wraps positions into the box and builds the rows from scratch.
  void build(Particles& p, const Bonds* bonds, const Box& box, bool wrap = true);
  // True if some pair may have come within `cutoff` without being listed:
  // rebuild_due(max_displacement(p, box), box).
  bool needs_rebuild(const Particles& p, const Box& box) const;
  // The two parts of that criterion: the largest displacement of a particle
  // since the build, measured in `box`; and whether twice a displacement
  // `moved` plus the affine change of a (cutoff + skin)-long separation
  // from the build's box to `box` exceeds the skin.
  double max_displacement(const Particles& p, const Box& box) const;
  bool rebuild_due(double moved, const Box& box) const;
  void invalidate() {
    offset.clear();
    generation = next_generation();
  }
  // Changes with every build and invalidation (in memory only), so that a
  // bound on the motion since the build, or a plan made from the rows
  // (ThreadRanges::readers, core/cpu/thread_ranges.hpp), can tell the list it was made for. A
  // new number every time in the whole process: two lists share one only as
  // copies of each other.
  std::uint64_t generation = 0;
  static std::uint64_t next_generation();

  // Reference state of the last build; checkpointed so a resumed run
  // rebuilds at the same steps as one never interrupted.
  std::vector<Vec3> s_ref;  // fractional positions at the build
  Box box_ref;
};

}  // namespace gp
