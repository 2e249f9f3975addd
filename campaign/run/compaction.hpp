#pragma once
// The compaction job: from its scene (or a branch state of its trunk, or its
// newest checkpoint) through the phi targets, with rows, checkpoints and
// target states. Decisions: top of jobs.cpp ("compact", "checkpoints",
// issue 25, explosions).
#include <cstdint>
#include <filesystem>
#include <limits>

#include "campaign/run/jobs.hpp"

namespace gp::run {

// A compaction run again only to write one target state that was lost (see
// run_measurement): from its newest checkpoint before the target's row (or
// from step 0) to that row, storing nothing else.
struct TargetRecompute {
  double target = std::numeric_limits<double>::quiet_NaN();
  std::int64_t before_step = -1;  // the row that crossed it (-1: not known)
  std::filesystem::path out;
  bool written = false;
};

JobOutcome run_compaction(const JobContext& ctx, const campaign::PlannedJob& job, TargetRecompute* rc = nullptr);

}  // namespace gp::run
