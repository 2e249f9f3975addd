#pragma once
// Velocity Verlet, in LAMMPS's order within a step:
//   half kick, drift; rebuild contacts if needed; force call (plasticity
//   first, damping with the half-step velocities); half kick; box deformation
//   and affine remap of positions.
// Measurements taken after a step see the virial of its force call, the
// full-step velocities and the volume after its box change.
//
// The Integrator holds a step's parameters and what it keeps between steps;
// setup(), step() and run() ask its backend (core/backend/backend.hpp, which
// defines them) for the work: the reference's plain steps or the CPU
// layer's fused ones (core/cpu/run.hpp). The plain step's pieces are here
// (namespace verlet), for every backend.
#include <cstddef>
#include <cstdint>

#include "core/forces/tally.hpp"
#include "core/integrate/deformation.hpp"
#include "core/state/box.hpp"

namespace gp {

struct System;
class ExplosionGuard;
class Backend;

struct Integrator {
  double dt = 0.1;          // timestep, units of tau (paper: 0.1)
  Deformation deformation;  // inactive by default

  // Whether run() folds the start of a step into its force call: where a
  // step's data streams from memory, the fold saves a pass over x, v and f
  // (beyond_cache: above fold_beyond_bytes, core/state/parallel.hpp); where
  // it stays in the caches the pass is cheap and the fold is not (never or
  // always, for the tests and benchmarks). The bits are the same.
  enum class FoldStarts { never, beyond_cache, always };
  FoldStarts fold_starts = FoldStarts::beyond_cache;
  // The bytes a step streams that decide beyond_cache.
  static std::size_t step_bytes(const System& s);

  // The backend that setup(), step() and run() ask (null: the CPU layer's,
  // cpu_backend()). Every backend gives the same bits.
  const Backend* backend = nullptr;

  // Builds the contact list and computes forces if they are not current.
  void setup(System& s);
  // One step; with `tally` the returned tally holds this step's energies and virial.
  ForceTally step(System& s, bool tally);
  // `steps` steps; the tally is that of the last step. The same bits as
  // calling step() `steps` times (with `guard`, and its require_stable
  // after each), but where nothing looks at the state between two steps
  // (not after the last; not when the guard would object; not across a
  // tilted box, which may flip) the second half kick and remap of one step
  // and the first half kick and drift of the next are one pass over the
  // particles instead of three. With fold_starts, that pass itself runs
  // inside the next step's force call, block by block as the sweep reaches
  // the blocks (FoldedStart, core/cpu/forces.hpp), when the contact
  // list's drift bound spares its check for that step (its drift is known
  // from the force call's preview); else on its own, before the check.
  // Without the fold, the pass runs in the force call's own region, each
  // thread's right after its sweep (NextStart, core/cpu/forces.hpp). That
  // is the CPU layer's run (core/cpu/run.hpp); the reference's is step()
  // after step().
  // Throws InstabilityError as require_stable does, at the step it would.
  // With `tally` false the last step is not tallied either (a stretch that
  // ends at no row: a tallied force call costs many untallied ones) and the
  // tally returned is zero, unless the backend tallies anyway (the domain
  // decomposition's does); the steps' bits are the same.
  ForceTally run(System& s, std::int64_t steps, const ExplosionGuard* guard = nullptr, bool tally = true);
  // The `tally` of the run in progress, for the backends' run().
  bool tally_last = true;

  // A bound on every particle's displacement since the contact list's last
  // exact check, grown by each drift (velocity_verlet.cpp), so that the
  // check (a pass over all positions) runs only when the bound could meet
  // the rebuild criterion: the decisions, and so the bits, are those of
  // checking every step. It holds only for the system, contact list, step
  // and box it was left at; anything else runs the exact check. Code that
  // moves particles outside the integrator invalidates the contact list,
  // as it must anyway. Scratch, not state.
  struct DriftBound {
    const System* system = nullptr;
    const void* positions = nullptr;  // the particles' x.data()
    std::int64_t step = -1;           // valid at the start of this step...
    std::uint64_t generation = 0;     // ...of this contact list...
    Box box;                          // ...in this box
    Box ref;                          // the box of the last exact check
    double moved = 0.0;               // bound on |h_ref (s_i - s_ref_i)| for every particle i
  };
  DriftBound drift_bound;
  // The largest |v|^2 after the last step's second half kick, measured in
  // that loop, and whether some velocity was NaN or infinite: what the
  // explosion guard tests, so that it need not pass over the velocities
  // again. Valid for that system at that step only.
  struct EndSpeed {
    const System* system = nullptr;
    const void* velocities = nullptr;  // the particles' v.data()
    std::int64_t step = -1;
    double v2_max = 0.0;  // over the finite |v|^2
    bool non_finite = false;
  };
  EndSpeed end_speed;
  std::uint64_t exact_checks = 0;  // counts the passes the bound did not spare, for the benchmarks
  std::uint64_t fused_steps = 0;   // steps whose end run() fused with the next one's start, for tests and benchmarks
  std::uint64_t folded_steps = 0;  // steps whose fused start ran inside their force call, likewise
  std::uint64_t made_after_sweep = 0;  // fused starts made by the force call before, after its sweep, likewise

  // The second half kick, the step count and clock, the box change and
  // remap: the end of step().
  void finish_step(System& s, double half);
};

// A force call of a backend: forces into s.particles.f, with `tally` the
// energies, virial and counts.
using ForceCall = ForceTally (*)(System& s, bool tally);

// The plain velocity Verlet step and its pieces, over any force call.
namespace verlet {
// Integrator::setup with this force call.
void setup(System& s, Integrator& integ, ForceCall forces);
// Integrator::step with this force call: setup, kick_drift, the contact
// list's check, the force call, Integrator::finish_step.
ForceTally step(System& s, Integrator& integ, bool tally, ForceCall forces);
// The first half kick and the drift; returns the largest |v|^2 after the kick.
double kick_drift(System& s, double half, double dt);
// The contact list's rebuild decision after a drift in which no particle
// moved more than `drift` (Integrator::DriftBound): whether the bound spares
// the exact check (true also without contacts), and the exact check.
bool check_spared(System& s, Integrator& integ, double drift);
// Whether the integrator's drift bound holds for this system, step, list
// and box (else check_spared is false whatever the drift).
bool bound_holds(const System& s, const Integrator& integ);
void exact_check(System& s, Integrator& integ);
// What an exact check leaves in the drift bound: the largest displacement
// since the build it measured, or that it rebuilt the list (a decomposed
// system measures and builds across its ranks, then records it here).
void checked(System& s, Integrator& integ, double moved, bool rebuilt);
void ensure_contacts_bounded(System& s, Integrator& integ, double drift);
}  // namespace verlet

}  // namespace gp
