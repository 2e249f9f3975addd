#pragma once
// What a scene builder made, for the user and the tests: counts, the
// packing fraction estimate, and how well the quench converged.
#include <cstdint>
#include <string>

namespace gp {

struct BuildReport {
  std::size_t particles = 0;
  std::size_t bonds = 0;
  double bonds_per_particle = 0.0;  // 2 x bonds / particles
  double phi = 0.0;                 // packing fraction estimate (phi_method says which)
  std::string phi_method;
  double pressure = 0.0;          // residual pressure of the quench before bonding, units k/d
  std::int64_t quench_steps = 0;  // steps of the quench (FIRE or damped)
  double max_force = 0.0;         // largest |f_i| left by the quench, units k d
};

}  // namespace gp
