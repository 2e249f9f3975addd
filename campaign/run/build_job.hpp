#pragma once
// The build job: a scene built, sorted, its clock at step 0, saved as
// <workdir>/scenes/<id>.h5 (reused when it reads back and is this job's).
// Also what a compaction calls to rebuild a lost scene (the same bits: it is
// deterministic from the seed). Decisions: top of jobs.cpp ("build").
#include "campaign/run/jobs.hpp"

namespace gp::run {

JobOutcome run_build(const JobContext& ctx, const campaign::PlannedJob& job);

}  // namespace gp::run
