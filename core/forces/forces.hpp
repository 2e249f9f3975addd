#pragma once
// One force call: bonds, then contacts, then external terms, for every
// particle, as the scene's effects say. Kernels are chosen once per call
// from tables of template instantiations (no branches on effects inside the
// loops). Threads split fixed blocks of particles; the result is the same
// to the bit for any thread count.
#include "core/forces/tally.hpp"
#include "core/state/parallel.hpp"

namespace gp {

struct System;

// How the bonds are walked: each bond once, added to both ends, where possible
// (bond_half.hpp; not for tallied calls or the cap r_eq), or every row with
// each bond twice (bond_loop.hpp). The same bits either way; `rows` is there
// for the tests and benchmarks that compare them.
enum class BondPath { once, rows };

// What the second half kick v + half f will find, measured by the force
// call while each block's forces are at hand: the largest |v + half f|^2
// (the same expression as the kick, so the same bits) and whether one was
// not finite. So the integrator knows what the explosion guard will judge
// before it kicks (Integrator::run).
struct KickPreview {
  double half = 0.0;  // dt / (2 m)
  double v2_max = 0.0;
  bool non_finite = false;
};

// Computes forces into system.particles.f (and applies plasticity). With
// `tally`, also energies, virial and counts; otherwise the tally is left zero.
// With `preview`, fills it in.
ForceTally compute_forces(System& system, bool tally, BondPath path = BondPath::once,
                          KickPreview* preview = nullptr);

}  // namespace gp
