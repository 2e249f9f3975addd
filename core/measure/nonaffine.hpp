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
#include <cstddef>

namespace gp {

struct System;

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
