#pragma once
// The CPU layer's force call: the reference's (core/forces/forces.hpp) to
// the bit, made fast. Force calls that tally nothing compute each bond once
// from the half list (bond_half.hpp) over thread ranges that follow the
// threads' measured speeds (thread_ranges.hpp); the call can judge the next
// half kick while each block's forces are at hand (KickPreview) and make a
// step's start and end inside its own sweep (FoldedStart, NextStart), which
// the CPU layer's run (run.hpp) asks for. What one call is to do is one
// ForceRequest.
#include <cstddef>

#include "core/forces/tally.hpp"
#include "core/state/parallel.hpp"

namespace gp {

struct System;

// How the bonds are walked: each bond once, added to both ends, where possible
// (bond_half.hpp; not for tallied calls or the cap r_eq), or every row with
// each bond twice (bond_loop.hpp). The same bits either way; `rows` is there
// for the tests and benchmarks that compare them.
enum class BondPath { once, rows };

// What the second half kick v + half f will find, judged by the force call
// while each block's forces are at hand: whether every |v + half f|^2 (the
// kick's expression, so the same bits) is within `v2_limit`, which is
// false when one is not finite. So the integrator knows what the explosion
// guard will judge before it kicks (Integrator::run; the limit is
// ExplosionGuard::v2_limit). With `next`, also the largest
// |(v + half f) + half f|^2, the speed after the next step's first half
// kick too when the two kicks are one pass: the drift that pass will make
// is known before it runs.
struct KickPreview {
  double half = 0.0;      // dt / (2 m)
  double v2_limit = 0.0;  // largest |v|^2 allowed
  bool next = false;
  bool sound = false;    // out
  double v2_next = 0.0;  // out, with next
};

// The start of this step, not yet made: the end of the last step and the
// start of this one for particles [i0, i1), apply(context, i0, i1), which
// reads their x, v and f and writes their x and v (Integrator::run). The
// force call runs it block by block, each block just before the first
// block whose sweep or contacts touch it, so that a block's x, v and f are
// in cache when the sweep reads them instead of being streamed by a pass
// of their own. Blocks another thread touches go first, before a barrier.
// No block is read before it moved and none after (every read of this
// call wants the moved state), so the bits are those of the pass followed
// by the force call.
struct FoldedStart {
  void (*apply)(const void* context, std::size_t i0, std::size_t i1);
  const void* context;
};

// The start of the next step, made by this force call once its forces are
// in: apply(context, i0, i1) ends this step and starts the next for
// particles [i0, i1) and returns the largest |v|^2 after the first half
// kick (Integrator::run). Each thread makes it for its own particles in the
// call's own region, right after its sweep: first the blocks that no other
// thread reads, while the other threads may still be sweeping, then, after
// a barrier (every sweep has read its last), the others. So a thread that
// finishes its sweep first has work instead of a wait, and the step has
// one region instead of two. With `verdict`, nothing moves before every
// block's preview is in (a barrier first), and nothing at all unless it is
// sound: the explosion guard judges the state the step ends in. Each
// particle's operations are those of the pass, so the same bits. Made only
// where the bond pass computes each bond once; `made` tells.
struct NextStart {
  double (*apply)(const void* context, std::size_t i0, std::size_t i1);
  const void* context;
  bool verdict = false;  // wait for a sound preview (which the call must then be given)
  bool made = false;     // out
  double v2_max = 0.0;   // out
};

// What one force call is to do.
struct ForceRequest {
  bool tally = false;  // energies, virial and counts (else the tally is left zero)
  BondPath path = BondPath::once;
  KickPreview* preview = nullptr;      // filled in
  const FoldedStart* start = nullptr;  // made first (where the bond pass computes each bond once,
                                       // folded into the sweep; else as a pass of its own)
  NextStart* next = nullptr;           // made last, where it can
};

// Computes forces into system.particles.f (and applies plasticity), as the
// request says.
ForceTally cpu_forces(System& system, const ForceRequest& request);

}  // namespace gp
