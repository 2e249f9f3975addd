#pragma once
// The compaction job: from its scene (or the state its trunk left for it,
// or its newest checkpoint) through the phi targets, with rows, checkpoints
// and target states; as a trunk of shared trajectories it hands its state
// off to its branches (trunk.hpp). Decisions: top of jobs.cpp ("compact",
// "checkpoints", issue 25, explosions, the testing hook).
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "campaign/checkpoint/checkpoint_set.hpp"
#include "campaign/run/jobs.hpp"
#include "campaign/run/progress.hpp"
#include "campaign/run/trunk.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/measure/packing_fraction.hpp"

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

// One run of a compaction job (an attempt, or a recomputation of a target
// state when `rc` is given): the state its parts share. All of the job's
// state beside the System is in every checkpoint's values (extra_now), so a
// resume continues with the bits of a run never interrupted.
class Compaction {
 public:
  Compaction(const JobContext& ctx, const campaign::PlannedJob& job, TargetRecompute* rc);
  JobOutcome run();

 private:
  enum class Start { resumed, branched, scene };
  // Resume or start: from the newest checkpoint that reads back and is this
  // job's, else (a branch) from the state its trunk left or kept for it,
  // else from the scene at step 0.
  Start start();
  void restore(checkpoint::Checkpoint& c);
  void report_passed() const;
  // One row: thermo and phi of the current state; judges targets, segment ends, stop.
  void take_row(const ForceTally& tally);
  PhiResult row_phi(const PhiOptions& po) const;
  void flush();
  checkpoint::CheckpointExtra extra_now() const;
  void checkpoint_now();
  void release(bool at_end);
  void hold();
  // The steps up to the stop; false when a signal stopped them first.
  bool run_stretches();

  // The testing hook GRAINPRESS_TEST_KILL_AT (its forms: top of jobs.cpp).
  struct KillHook {
    std::int64_t step = -1;
    int checkpoint = 0;  // kill during the K-th checkpoint write (0: never)
    std::string job;     // only in this job (empty: any)
  };
  static KillHook kill_hook();

  // In a group (jobs.hpp, JobGroup; never a recomputation, which runs on
  // the leader alone): runs `f` on every rank, then throws on every rank
  // the first rank's error if any had one, so the group leaves the job
  // together, never one rank waiting in a collective for another.
  template <class F>
  void together(F&& f);

  const JobContext& ctx_;
  const campaign::PlannedJob& job_;
  const JobGroup* const group_;
  const bool writes_;  // this rank writes the job's files (jobs.hpp, JobContext::writes)
  const campaign::CampaignSpec& spec_;
  const campaign::ProtocolSpec& prot_;
  TargetRecompute* const rc_;
  std::vector<double> targets_;  // ascending
  const campaign::CompactionJob cj_;
  const checkpoint::CheckpointSet set_;
  const KillHook kill_;

  System s_;
  Integrator integ_;
  int phi_segment_ = -1;           // spec index of the pending segment whose end the rows judge (until_phi or adaptive)
  double pending_end_ = INFINITY;  // the strain at which a pending adaptive segment ends (infinity: none)
  // Targets by value, never by index (the list may change between runs):
  // the largest phi judged at any row so far (jobs.cpp, "phi near a threshold") decides which targets are
  // behind (next_target_ = how many are <= it), and `written_` which of those
  // have a state (target value -> the step of the row that crossed it).
  std::size_t next_target_ = 0;
  double phi_max_ = -INFINITY;
  std::map<double, std::int64_t> written_;
  // The watched maximum is exact (covers every force call since step 0)
  // while the watch has never been off; only then may states be kept for
  // branches by it.
  bool watch_exact_ = true;
  double watched_ = 0.0;  // trunk: running max of |r - r0|/r0 over every force call, as restored
  double next_strain_ckpt_;
  double max_strain_hist_ = 0.0;
  bool finished_ = false;
  double last_phi_ = std::numeric_limits<double>::quiet_NaN();

  Trunk trunk_;  // a trunk's branches and ladder still to hand off
  JobOutcome out_;
  Progress progress_;
  std::chrono::steady_clock::time_point last_ckpt_;
  std::vector<store::TimeseriesRow> rows_;  // not stored yet
};

}  // namespace gp::run
