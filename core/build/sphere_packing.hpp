#pragma once
// The DEM reference for a packing of grains: N monodisperse spheres of
// diameter D in a periodic cube, jammed at a small target pressure.
//
// Units inside: D = 1, contact stiffness k_sphere = 1, mass 1. Spheres repel
// harmonically, k_sphere (D - r); the cell is filled by random insertion at
// phi_start (well above jamming), minimised by FIRE, then its volume is
// changed affinely (regula falsi, Illinois variant, on P(phi)) and the
// packing re-minimised, until the pressure is within p_rel_tol of p_target.
// P D / k_sphere ~ 1e-4 leaves the spheres overlapping by ~1e-4 D: the
// packing sits just above jamming, as the paper's initial states do.
#include <cstdint>
#include <vector>

#include "core/build/fire.hpp"
#include "core/state/vec3.hpp"

namespace gp {

struct SpherePackingOptions {
  std::size_t n = 16;
  std::uint64_t seed = 1;
  double p_target = 1e-4;   // target pressure, units k_sphere / D
  double p_rel_tol = 0.1;   // |P / p_target - 1| below this ends the search
  double phi_start = 0.70;  // insertion packing fraction (above random close packing 0.64)
  int max_iterations = 80;  // volume changes before giving up (std::runtime_error)
  FireOptions fire;         // f_tol is set to 1e-3 p_target D^2 unless given (> 0 here)
  double f_tol = 0.0;
};

struct SpherePacking {
  double side = 0.0;            // cube edge, units of D
  std::vector<Vec3> centres;    // in [0, side)^3, units of D
  double phi = 0.0;             // n (pi/6) / side^3
  double pressure = 0.0;        // units k_sphere / D
  int iterations = 0;           // volume changes made
  std::int64_t fire_steps = 0;  // FIRE steps over all minimisations
};

SpherePacking jammed_sphere_packing(const SpherePackingOptions& o);

}  // namespace gp
