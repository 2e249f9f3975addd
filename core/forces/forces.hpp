#pragma once
// One force call: bonds, then contacts, then external terms, for every
// particle, as the scene's effects say. Kernels are chosen once per call
// from tables of template instantiations (no branches on effects inside the
// loops). Threads split fixed blocks of particles; the result is the same
// to the bit for any thread count.
#include "core/forces/tally.hpp"

namespace gp {

struct System;

// Particles per block of the deterministic reduction (fixed, never derived
// from the thread count).
inline constexpr std::size_t force_block_size = 512;

// How the bonds are walked: each bond once, added to both ends, where possible
// (bond_half.hpp; not for tallied calls or the cap r_eq), or every row with
// each bond twice (bond_loop.hpp). The same bits either way; `rows` is there
// for the tests and benchmarks that compare them.
enum class BondPath { once, rows };

// Computes forces into system.particles.f (and applies plasticity). With
// `tally`, also energies, virial and counts; otherwise the tally is left zero.
ForceTally compute_forces(System& system, bool tally, BondPath path = BondPath::once);

}  // namespace gp
