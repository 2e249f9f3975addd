#pragma once
// Velocity Verlet, in LAMMPS's order within a step:
//   half kick, drift; rebuild contacts if needed; force call (plasticity
//   first, damping with the half-step velocities); half kick; box deformation
//   and affine remap of positions.
// Measurements taken after a step see the virial of its force call, the
// full-step velocities and the volume after its box change.
#include <cstdint>

#include "core/forces/tally.hpp"
#include "core/integrate/deformation.hpp"

namespace gp {

struct System;

struct Integrator {
  double dt = 0.1;           // timestep, units of tau (paper: 0.1)
  Deformation deformation;   // inactive by default

  // Builds the contact list and computes forces if they are not current.
  void setup(System& s);
  // One step; with `tally` the returned tally holds this step's energies and virial.
  ForceTally step(System& s, bool tally);
  // `steps` steps; the tally is that of the last step.
  ForceTally run(System& s, std::int64_t steps);
};

}  // namespace gp
