#pragma once
// Shared trajectories (issue 7, made safe after faults in issue 25): the
// trunk's side (the branches it has not released yet, the strain ladder of
// states it keeps for branches planned later, the state it holds at every
// row, the hand-off), the branch's side (the state it starts from), and the
// one function that turns a trunk's state into a branch's. Which jobs share
// is decided in plan.hpp; the decisions are at the top of jobs.cpp
// ("Shared trajectories", and issue 25's watch and branch states).
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "campaign/checkpoint/checkpoint.hpp"
#include "campaign/run/jobs.hpp"

namespace gp::run {

// A trunk's state (its System and what its checkpoint holds beside it) as
// the state of `branch`: the branch's model, effects and canonical string,
// and no watch of its own. All else is the trunk's, the watched maximum in
// the values included (a branch file keeps it: the branch checks it).
checkpoint::Checkpoint branch_state(System trunk_state, checkpoint::CheckpointExtra x,
                                    const campaign::CampaignSpec& spec, const campaign::PlannedJob& branch);

// The state a branch with no checkpoint of its own starts from: the branch
// file its trunk wrote for it, else the trunk's kept ladder state of the
// largest strain <= its eps_p; empty (it runs from step 0) when it is no
// branch or neither is usable. Each state not used is reported (a warn event).
std::optional<checkpoint::Checkpoint> find_branch_start(const JobContext& ctx, const campaign::PlannedJob& branch);

// The target states (phis) the trunk wrote before the branch's step, copied
// as the branch's own. One that cannot be read is reported and left out: the
// branch's measurement of it recomputes it.
void share_trunk_targets(const JobContext& ctx, const campaign::PlannedJob& branch, const std::vector<double>& phis);

// The trunk's side of a compaction: what it has still to hand off (branches
// not released, ladder strains ahead) and the state it holds for that.
class Trunk {
 public:
  Trunk() = default;  // no branches and no ladder: a job that is no trunk, or a recomputation
  // The branches of `trunk` not released yet (eps_p ascending) and the
  // ladder strains still ahead, for the trunk at `step` with watched maximum
  // `watched`. A branch state written by an earlier attempt releases its
  // branch again (a no-op if it was); one that is unusable is reported and
  // its branch stays pending. A watch that is not exact releases every
  // pending branch at once (to start from a kept state or step 0) and keeps
  // no ladder.
  Trunk(const JobContext& ctx, const campaign::PlannedJob& trunk, double watched, bool watch_exact, std::int64_t step);

  // Something is left to hand off: the trunk must watch its bond strain.
  bool watching() const { return has_pending() || !ladder_.empty(); }
  bool has_pending() const { return !pending_.empty(); }

  // Holds the state `s` of a row (or before a checkpoint), with its values.
  void hold(const System& s, checkpoint::CheckpointExtra x);
  // Releases every pending branch whose eps_p the watched maximum of `s`
  // has passed (from the held state) and, at the end, all others (from `s`,
  // with the values `values_now` gives); keeps the states of the ladder
  // strains passed the same way. When nothing is left the held state goes.
  void release(const System& s, bool at_end, const std::function<checkpoint::CheckpointExtra()>& values_now);

 private:
  void branch_off(const campaign::PlannedJob& b, const System& from, checkpoint::CheckpointExtra x) const;
  void keep_for_ladder(double l, const System& from, const checkpoint::CheckpointExtra& x) const;

  const JobContext* ctx_ = nullptr;
  const campaign::PlannedJob* job_ = nullptr;
  std::vector<const campaign::PlannedJob*> pending_;
  std::vector<double> ladder_;
  std::optional<System> held_;
  checkpoint::CheckpointExtra held_extra_;
  double held_watched_ = 0.0;
};

}  // namespace gp::run
