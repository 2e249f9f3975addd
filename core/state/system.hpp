#pragma once
// Everything one simulation is: box, particles, bonds, the model and the
// effects it names, the contact list and the clock.
#include <cstdint>
#include <utility>
#include <vector>

#include "core/effects/effect_table.hpp"
#include "core/neighbor/contact_list.hpp"
#include "core/state/bonds.hpp"
#include "core/state/box.hpp"
#include "core/state/model.hpp"
#include "core/state/particles.hpp"

namespace gp {

struct System {
  Box box;
  Particles particles;
  Bonds bonds;
  Model model;
  Effects effects;
  ContactList contacts;

  // The clock: time = time_origin + (step - step_origin) dt, computed, never
  // accumulated, so that slow deformations follow the elapsed time exactly.
  // The origin moves only when the timestep changes.
  std::int64_t step = 0;
  double time = 0.0;  // units of tau
  std::int64_t step_origin = 0;
  double time_origin = 0.0;
  double clock_dt = 0.0;  // timestep the clock runs at (0: not yet set)

  // Non-affine displacement of each particle: the integral of v dt, which
  // leaves out the affine remap of the box deformation. Tracked only while
  // non-empty (resize to n to start; the paper's appendix, Fig. 10).
  std::vector<Vec3> nonaffine;

  bool forces_current = false;  // particles.f belongs to the current state (checkpointed)

  // Shared trajectories (issue 7): with watch_bond_strain on, every force
  // call raises watched_bond_strain to the largest |r - r0|/r0 of any bond,
  // computed with the force pass's own r. While it stays <= eps_p no bond of
  // a run with that eps_p yields, so that run is this one, bit for bit. Not
  // part of the physical state: the job that asks for it keeps it.
  bool watch_bond_strain = false;
  double watched_bond_strain = 0.0;

  // Scratch of the force call: how the threads split the bond pass, moved
  // towards equal times call by call (core/forces/forces.cpp). Not state:
  // the result does not depend on it.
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
    // For a step's start folded into the force call (compute_forces'
    // FoldedStart): for each block c, the lowest and the highest block whose
    // sweep or contacts read a particle of c or add to its force (c itself
    // among them), over the bonds of the half list and the contact list
    // these generations name.
    struct Readers {
      std::vector<std::uint32_t> first, last;
      std::uint64_t bonds = 0, contacts = 0;  // BondHalfList::generation, ContactList::generation (0: none)
      std::size_t n = 0;
    } readers;
  } force_ranges;

  std::size_t size() const { return particles.size(); }
  // Reorders particles cell by cell, cells of 2 d in rows along x, rows in
  // layers along y, layers along z, for memory locality of the bond and
  // contact loops (ids kept; within a cell by id). A cell is wider than a
  // bond (1.5 d), so a particle's partners lie in the 27 cells around its
  // own, and the sweep reads each array in a few sequential streams (its
  // own row, the rows beside it and those of the next layer) that the
  // hardware prefetches. Measured against a Morton order of cells of d
  // (docs/performance.md).
  void sort_spatially();
  // Checks sizes, indices and finiteness; throws std::invalid_argument.
  void check() const;
};

}  // namespace gp
