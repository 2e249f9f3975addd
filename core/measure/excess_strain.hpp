#pragma once
// Per-particle average excess strain above yield: for each bond of a
// particle, max(0, |e| - eps_p) with e = (r - r0)/r0, averaged over the
// particle's bonds (0 for a particle without bonds). The colouring of the
// paper's Fig. 2.
#include <vector>

namespace gp {

struct System;

std::vector<double> per_particle_excess_strain(const System& s);

}  // namespace gp
