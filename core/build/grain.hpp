#pragma once
// One grain (paper Sec. 2): a sphere of radius R cut from an amorphous
// packing, its surface smoothed with a repulsive spherical wall, then bonded
// within 1.5 d.
//
// Steps: (1) amorphous packing of side >= 2R + 4 d; (2) keep the particles
// whose centres lie within cut_radius (default R) of the packing's centre;
// (3) relax them with harmonic contacts between all pairs plus the wall of
// WallSpherical (it pushes centres back inside wall_radius - d/2; default
// wall_radius = R + d/2, touching the particles centred at R, so the grain
// keeps the density of the solid it was cut from) until converged; (4) remove the wall; (5) bond all pairs
// within 1.5 d. The grain sits at the centre of a periodic cube of side
// 2R + 4 d, wide enough that it never meets its own images; grain id 1.
#include <cstdint>
#include <vector>

#include "core/build/amorphous_packing.hpp"

namespace gp {

struct GrainOptions {
  double radius = 4.0;  // R, units of d
  std::uint64_t seed = 1;
  double cut_radius = 0.0;   // <= 0: R
  double wall_radius = 0.0;  // <= 0: R + d/2 (centres end within R, up to the wall's compliance)
  double k_wall = 1.0;       // wall stiffness, units k
  AmorphousOptions packing;  // side and seed are set from radius and seed
  // smoothing relaxation (FIRE) against the wall until every |f_i| < 1e-4 k d
  // (the surface is then flat to ~1e-4 d; see AmorphousOptions::fire)
  FireOptions relax = [] {
    FireOptions f;
    f.f_tol = 1e-4;
    return f;
  }();
};

System grain(double radius, std::uint64_t seed, BuildReport* report = nullptr);
System grain(const GrainOptions& o, BuildReport* report = nullptr);

// Positions of a grain's particles relative to its centre of box (the wall
// centre), in particle order.
std::vector<Vec3> grain_offsets(const System& g);

}  // namespace gp
