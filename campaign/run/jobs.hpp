#pragma once
// The three kinds of job, each one function: build a scene, compact it
// (through the phi targets, with checkpoints, resumable), measure at a target.
// Decisions are written at the top of jobs.cpp.
#include <atomic>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "campaign/plan/plan.hpp"
#include "campaign/run/sink.hpp"

namespace gp {
class Backend;
}

namespace gp::run {

// A compaction run by a group of ranks (--ranks-per-job K > 1,
// rank_group.hpp): every rank of the group runs the same Compaction, in
// step, through the group's decomposed backend; only the leader writes
// files and sends to its sink (the others' sink discards). What only the
// leader knows (the wall clock, a signal, its own write errors) is agreed
// through these collectives of the group.
class JobGroup {
 public:
  virtual ~JobGroup() = default;
  virtual const Backend& backend() const = 0;
  virtual bool leader() const = 0;
  // The message of the group's lowest rank whose `mine` is not empty, on
  // every rank ("" if none).
  virtual std::string first_error(const std::string& mine) const = 0;
  // The leader's `value`, on every rank.
  virtual int leader_says(int value) const = 0;
  // This rank's place in the group (the leader's is 0) and the group's size.
  virtual int rank() const = 0;
  virtual int size() const = 0;
  // `v` added element by element over the group, on every rank (integers:
  // exact in any order; the group's split of a row's phi).
  virtual void sum(std::vector<std::uint64_t>& v) const = 0;
};

// What a job may touch while it runs.
struct JobContext {
  const campaign::CampaignSpec* spec = nullptr;
  const campaign::Plan* plan = nullptr;  // the trunk of shared trajectories looks up its branches here
  std::filesystem::path workdir;         // scenes/, checkpoints/, targets/, snapshots/ live here
  ResultSink* sink = nullptr;
  const volatile std::sig_atomic_t* stop = nullptr;  // set by SIGINT/SIGTERM (signals.hpp)
  int rank = 0;
  const JobGroup* group = nullptr;  // null: the job runs in this process alone
  // This rank writes the job's files and rows (a group's leader, or alone).
  bool writes() const { return !group || group->leader(); }
};

struct JobOutcome {
  store::JobStatus status = store::JobStatus::done;  // done, interrupted or failed
  std::string error;
  std::int64_t particle_steps = 0;  // computed in this attempt
};

JobOutcome run_job(const JobContext& ctx, const campaign::PlannedJob& job);

// Files of the work directory.
std::filesystem::path scene_path(const std::filesystem::path& workdir, const std::string& build_id);
std::filesystem::path checkpoint_dir(const std::filesystem::path& workdir);
std::filesystem::path target_path(const std::filesystem::path& workdir, const std::string& compact_id,
                                  double target_phi);
// The state a branch of a shared trajectory starts from, written by its trunk.
std::filesystem::path branch_path(const std::filesystem::path& workdir, const std::string& branch_id);
std::filesystem::path snapshot_path(const std::filesystem::path& workdir, const std::string& compact_id,
                                    double target_phi);

// The seed of the cheap phi estimate of a compaction's row at `step`: depends
// on the job's trajectory id (the job without its eps_p) and the step only, so
// a resumed run and every branch of a shared trajectory sample the same points.
std::uint64_t tracking_seed(const std::string& job_id, std::int64_t step);
inline constexpr std::size_t tracking_points = 20000;  // phi error ~ sqrt(phi(1-phi)/2e4) ~ 3.5e-3
// Near a phi that a row judges (a target, an until_phi, the stop phi) the
// row's phi is measured again with this many points (error ~4.6e-4 at
// phi 0.7), so that the crossing is judged on it (top of jobs.cpp, "phi near
// a threshold"); `near_sigmas` tracked errors below the threshold is near
// (a row whose tracked phi is further below, 0.13% of them at the crossing,
// does not cross: the crossing comes a row later, on many points). The
// window holds ~0.0105 / (phi's change per row) rows per threshold (its cost:
// docs/campaigns.md, "Targets and switches near their phi").
inline constexpr std::size_t near_threshold_points = 1000000;
inline constexpr double near_sigmas = 3.0;
// Its seed: another stream than the tracked phi's at the same step.
inline std::uint64_t near_threshold_seed(std::uint64_t tracking) { return tracking ^ 0xD1B54A32D192ED03ull; }

}  // namespace gp::run
