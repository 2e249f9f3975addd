#pragma once
// Bonds between every pair of particles closer than `cutoff` (paper and
// DESIGN: 1.5 d), with r0 their current length (minimum image), so the
// solid starts stress-free. Existing bonds are replaced.
#include <cstddef>

namespace gp {

struct System;

// Pairs are found with the contact list's cell machinery (periodic images
// included). Throws std::invalid_argument if the box is narrower than
// 2 x cutoff (a pair would be seen through two images, and the bond kernels'
// minimum image would be ambiguous). Invalidates the contact list (bonded
// pairs leave it). With `same_grain_only`, pairs of particles in different
// grains (different grain ids) are not bonded.
void bond_within(System& s, double cutoff = 1.5, bool same_grain_only = false);

// Mean bonds per particle, 2 x bonds / particles.
double bonds_per_particle(const System& s);

}  // namespace gp
