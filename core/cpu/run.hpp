#pragma once
// The CPU layer's steps: Integrator::run's fused and folded steps (see
// core/integrate/velocity_verlet.hpp), the same bits as the plain step
// after step. Where nothing looks at the state between two steps, the
// second half kick and remap of one step and the first half kick and drift
// of the next are one pass over the particles (StepStart), made inside the
// force call where it can (FoldedStart, NextStart: forces.hpp).
#include <cstdint>

#include "core/forces/tally.hpp"

namespace gp {

struct System;
struct Integrator;
class ExplosionGuard;

// The CPU layer's force call for a plain step (a ForceCall): cpu_forces
// with nothing but the tally asked for.
ForceTally cpu_step_forces(System& s, bool tally);

// `steps` steps of integ, fused where nothing looks between them; the
// tally is that of the last step, when integ.tally_last (Integrator::run).
ForceTally cpu_run(System& s, Integrator& integ, std::int64_t steps, const ExplosionGuard* guard);

}  // namespace gp
