#pragma once
// Non-affine displacement: each particle's displacement integrated from its
// velocity over time, leaving out the affine remap that the box deformation
// applies to positions (the paper's appendix, footnote to Fig. 10: its mean
// magnitude roughly doubles between 40% and 50% strain, where the particle
// discretisation of elasticity breaks down). Units of d.
//
// The integral itself is kept by Integrator::step in System::nonaffine while
// that vector is non-empty; it survives System::sort_spatially (permuted
// with the particles).
#include <cmath>
#include <cstddef>

#include "core/state/vec3.hpp"

namespace gp {

struct System;

// One step's drift added to a particle's displacement with Neumaier's
// compensation, per component (one running sum and its error term): a
// displacement of 1e5 d summed from steps of 1e-2 d keeps its digits
// instead of losing ~1 ulp of the sum per step.
inline void add_compensated(double& sum, double& comp, double x) {
  const double t = sum + x;
  comp += std::fabs(sum) >= std::fabs(x) ? (sum - t) + x : (x - t) + sum;
  sum = t;
}
inline void add_compensated(Vec3& sum, Vec3& comp, double dx, double dy, double dz) {
  add_compensated(sum.x, comp.x, dx);
  add_compensated(sum.y, comp.y, dy);
  add_compensated(sum.z, comp.z, dz);
}

// Gives the compensation its length where only the sum was set (zero).
void ensure_nonaffine_comp(System& s);
// Particle i's tracked displacement: the sum with its compensation, d.
Vec3 nonaffine_displacement(const System& s, std::size_t i);

struct NonaffineStats {
  double mean = 0.0;  // mean of |u| over particles, d
  double rms = 0.0;   // sqrt(mean of |u|^2), d
  double max = 0.0;   // max |u|, d
};

// Starts (or restarts) tracking: one zero displacement per particle.
void start_nonaffine_tracking(System& s);
// Stops tracking (the integrator then pays nothing for it).
void stop_nonaffine_tracking(System& s);
// Statistics of System::nonaffine; throws std::logic_error when tracking was
// not started (or the particle count changed since). Deterministic for any
// thread count (fixed blocks summed in order).
NonaffineStats nonaffine_stats(const System& s);

}  // namespace gp
