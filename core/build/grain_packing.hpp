#pragma once
// The paper's initial state (Sec. 2): N grains placed on a jammed DEM packing
// of spheres of diameter 2R, each in a uniformly random orientation, the box
// then expanded slightly (affinely on the grain centres, grains rigid) until
// no two particles of different grains are closer than d: the packing sits
// on the verge of jamming with no granular contact.
//
// Grains are copies of a few templates built by grain() (template t from its
// own seed); grain g (1-based id) is a copy of template (g - 1) mod T.
// Particles get grain ids 1..N and global ids 1..N_total, grain by grain;
// bonds join particles of one grain only, r0 = their length in the scene.
#include <cstdint>

#include "core/build/grain.hpp"
#include "core/build/sphere_packing.hpp"

namespace gp {

struct GrainPackingOptions {
  std::size_t grains = 16;  // N
  double radius = 4.0;      // grain radius R, units of d
  std::uint64_t seed = 1;
  std::size_t templates = 4;  // distinct grains built (at most N)
  double p_target = 1e-4;     // DEM pressure, units k_sphere / (2R)
  GrainOptions grain;         // radius and seed set per template
};

struct GrainPackingReport : BuildReport {
  double dem_phi = 0.0;        // packing fraction of the DEM spheres (diameter 2R)
  double dem_pressure = 0.0;   // units k_sphere / (2R)
  double expansion = 1.0;      // edge length factor applied to the DEM box
  double grain_particles = 0;  // mean particles per grain
};

System grain_packing(std::size_t n_grains, double radius, std::uint64_t seed, GrainPackingReport* report = nullptr);
System grain_packing(const GrainPackingOptions& o, GrainPackingReport* report = nullptr);

}  // namespace gp
