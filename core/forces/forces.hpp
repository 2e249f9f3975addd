#pragma once
// The reference force call: bonds, then contacts, then external terms, for
// every particle, as the scene's effects say, each bond computed in the
// rows of both its ends (bond_loop.hpp). Threads split fixed blocks of
// particles (force_block_size, core/state/parallel.hpp); the result is the
// same to the bit for any thread count. The CPU layer's force call
// (core/cpu/forces.hpp) gives the same bits faster; the backends
// (core/backend/backend.hpp) choose between them.
#include "core/forces/tally.hpp"
#include "core/state/parallel.hpp"

namespace gp {

struct System;

// Computes forces into system.particles.f (and applies plasticity). With
// `tally`, also energies, virial and counts; otherwise the tally is left zero.
ForceTally reference_forces(System& system, bool tally);

// The same call, its terms left unrounded: the exact sums of the particles
// [0, system.size()) (a rank's owned particles under domain decomposition,
// merged over ranks before rounding once). With `tally`, everything;
// otherwise only max_bond_strain (when watched). reference_forces is these
// sums rounded (TallySums::value), to the bit.
void reference_force_sums(System& system, bool tally, TallySums& out);

}  // namespace gp
