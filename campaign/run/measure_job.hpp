#pragma once
// The measurement job: phi, pressure, moduli, bond-strain statistics and
// optionally a LAMMPS dump of the state a compaction wrote at one target; a
// lost or damaged target state is recomputed by its compaction first.
// Decisions: top of jobs.cpp ("measure", and issue 25's target states).
#include "campaign/run/jobs.hpp"

namespace gp::run {

JobOutcome run_measurement(const JobContext& ctx, const campaign::PlannedJob& job);

}  // namespace gp::run
