#pragma once
// Everything one simulation is: box, particles, bonds, the model and the
// effects it names, the contact list and the clock.
#include <cstdint>
#include <vector>

#include "core/effects/effect_table.hpp"
#include "core/neighbor/contact_list.hpp"
#include "core/state/bonds.hpp"
#include "core/state/box.hpp"
#include "core/state/model.hpp"
#include "core/state/particles.hpp"
#include "core/system/scratch.hpp"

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
  // Its compensation (Neumaier, core/measure/nonaffine.hpp): the low-order
  // part the running sum has lost, per component; the same length.
  std::vector<Vec3> nonaffine_comp;

  bool forces_current = false;  // particles.f belongs to the current state (checkpointed)

  // Shared trajectories (issue 7): with watch_bond_strain on, every force
  // call raises watched_bond_strain to the largest |r - r0|/r0 of any bond,
  // computed with the force pass's own r. While it stays <= eps_p no bond of
  // a run with that eps_p yields, so that run is this one, bit for bit. Not
  // part of the physical state: the job that asks for it keeps it.
  bool watch_bond_strain = false;
  double watched_bond_strain = 0.0;

  // Scratch of the layers that compute on this system (the CPU layer's
  // thread ranges: core/cpu/thread_ranges.hpp), opaque here. Not state:
  // the result does not depend on it; a copy starts without it.
  Scratch scratch;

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
