#pragma once
// What the job files share about the states they keep beside the System:
// the values a checkpoint holds by name, the name under which a compaction
// records a target it wrote, and writing a state file that other processes
// may be reading or writing at the same time. Decisions: top of jobs.cpp.
#include <filesystem>
#include <string>

#include "campaign/checkpoint/checkpoint.hpp"
#include "campaign/run/jobs.hpp"

namespace gp::run {

// The value `key` of a checkpoint's values, or `fallback` if it has none.
double extra_value(const checkpoint::CheckpointExtra& x, const char* key, double fallback);

// The key under which a compaction's checkpoints record that it wrote the
// state of target t (the value: the step of the row that crossed it).
std::string target_key(double t);

// Writes a file that other processes may be reading or writing at the same
// time (a scene rebuilt by a compaction, a target state recomputed by a
// measurement: under MPI two jobs may do it at once): through a name of this
// process's own, then renamed over `path`, so `path` is always a whole file.
void write_replacing(const JobContext& ctx, const std::filesystem::path& path, const System& s,
                     const checkpoint::CheckpointExtra& x);

}  // namespace gp::run
