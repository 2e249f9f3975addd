#include "campaign/run/trunk.hpp"

#include <cmath>
#include <cstdio>
#include <iterator>

#include "campaign/checkpoint/checkpoint_set.hpp"
#include "campaign/run/state_files.hpp"

namespace gp::run {

namespace fs = std::filesystem;
using campaign::PlannedJob;
using checkpoint::Checkpoint;
using checkpoint::CheckpointExtra;

namespace {

// Branch points for branches not planned yet: a trunk keeps, for each of
// these bond strains up to its largest branch's eps_p, its last state whose
// watched maximum was still at most that strain (at most six states per
// trunk, each the size of a checkpoint). A branch added later with eps_p e
// starts from the one for the largest of them <= e: it shares the trunk's
// steps up to where the largest bond strain passed that value, at most a
// factor of about 3 below e while e is within the ladder.
constexpr double strain_ladder[] = {1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3};
fs::path ladder_path(const fs::path& w, const std::string& trunk, double strain) {
  char label[32];
  std::snprintf(label, sizeof label, "%g", strain);
  return w / "branches" / (trunk + ".strain" + label + ".h5");
}

// Why a branch state (written by the trunk for `branch`) may not be its
// start, or empty: it must be the branch's, and its watched maximum (kept in
// it since issue 25; older files lack it and were checked when written) at
// most the branch's eps_p and exact.
std::string branch_state_problem(const Checkpoint& c, const PlannedJob& branch) {
  const double w = extra_value(c.extra, "watched_bond_strain", 0.0);
  if (c.extra.job_params != branch.canonical) return "it belongs to another job";
  if (!(w <= branch.eps_p)) return "its watched bond strain " + std::to_string(w) + " exceeds eps_p";
  if (extra_value(c.extra, "watch_exact", 1) == 0) return "its watched bond strain is not exact";
  return {};
}

}  // namespace

Checkpoint branch_state(System trunk_state, CheckpointExtra x, const campaign::CampaignSpec& spec,
                        const PlannedJob& branch) {
  const campaign::CompactionJob bj = campaign::compaction_job(spec, branch.variant, branch.seed, branch.eps_p);
  Checkpoint c{std::move(trunk_state), std::move(x)};
  c.system.model = bj.model;
  c.system.effects = bj.effects;
  c.system.watch_bond_strain = false;
  c.system.watched_bond_strain = 0.0;
  c.extra.job_params = branch.canonical;
  return c;
}

std::optional<Checkpoint> find_branch_start(const JobContext& ctx, const PlannedJob& job) {
  if (job.trunk.empty()) return std::nullopt;
  // The state its trunk left for it. It is checked like any state: it reads
  // back, it is this job's, and its watched maximum (kept in it since issue
  // 25) is at most this job's eps_p. One that fails is reported and not
  // used: the job starts from a kept ladder state below its eps_p, or from
  // step 0 (never from a later state).
  if (const fs::path bp = branch_path(ctx.workdir, job.id); fs::exists(bp)) {
    std::string why;
    try {
      Checkpoint c = checkpoint::read_checkpoint(bp);
      why = branch_state_problem(c, job);
      if (why.empty()) return c;
    } catch (const checkpoint::CheckpointError& e) {
      why = e.what();
    }
    ctx.sink->log_event(store::Level::warn,
                        "branch state " + bp.string() + " rejected (" + why +
                            "): starting from a state its trunk kept below eps_p, or from step 0",
                        job.id);
  }
  // A branch with neither checkpoints nor a branch file (added to the sweep
  // after its trunk finished, or its trunk failed first) starts from the
  // trunk's state kept for the largest ladder strain at most its eps_p:
  // there no bond of this job has yielded yet, so that state, with this
  // job's model, is this job's own.
  const PlannedJob* trunk_job = ctx.plan ? ctx.plan->find(job.trunk) : nullptr;
  // A ladder state is used only if its watched maximum is exact and at most
  // both its strain and this job's eps_p (files kept before issue 25 do not
  // say whether it was exact: a resume could lose the watch, so they are not
  // used).
  for (std::size_t k = std::size(strain_ladder); trunk_job && k-- > 0;) {
    const fs::path f = ladder_path(ctx.workdir, job.trunk, strain_ladder[k]);
    if (strain_ladder[k] > job.eps_p || !fs::exists(f)) continue;
    try {
      Checkpoint c = checkpoint::read_checkpoint(f);
      const double w = extra_value(c.extra, "watched_bond_strain", INFINITY);
      if (c.extra.job_params != trunk_job->canonical || !(w <= job.eps_p) || !(w <= strain_ladder[k]) ||
          extra_value(c.extra, "watch_exact", 0) != 1) {
        ctx.sink->log_event(store::Level::warn,
                            "trunk state " + f.string() + " not used: its watched bond strain is not known to be <= " +
                                std::to_string(strain_ladder[k]),
                            job.id);
        continue;
      }
      Checkpoint start = branch_state(std::move(c.system), std::move(c.extra), *ctx.spec, job);
      // Unlike a branch file's, the trunk's watched maximum (checked above)
      // is not carried on into the branch's own values.
      start.extra.values.erase("watched_bond_strain");
      return start;
    } catch (const checkpoint::CheckpointError& e) {
      ctx.sink->log_event(store::Level::warn, "trunk state " + f.string() + " rejected: " + e.what(), job.id);
    }
  }
  return std::nullopt;
}

void share_trunk_targets(const JobContext& ctx, const PlannedJob& branch, const std::vector<double>& phis) {
  for (const double t : phis) {
    const fs::path src = target_path(ctx.workdir, branch.trunk, t);
    try {
      Checkpoint c = checkpoint::read_checkpoint(src);
      const Checkpoint b = branch_state(std::move(c.system), std::move(c.extra), *ctx.spec, branch);
      const fs::path out = target_path(ctx.workdir, branch.id, t);
      checkpoint::write_checkpoint(out, b.system, b.extra);
      record_artifact(*ctx.sink, store::ArtifactKind::target, branch.id, out, t, b.system.step);
    } catch (const checkpoint::CheckpointError& e) {
      ctx.sink->log_event(store::Level::warn,
                          "trunk target state " + src.string() + " unusable (" + e.what() +
                              "): the measurement at phi " + std::to_string(t) + " will recompute it",
                          branch.id);
    }
  }
}

Trunk::Trunk(const JobContext& ctx, const PlannedJob& job, double watched, bool watch_exact, std::int64_t step)
    : ctx_(&ctx), job_(&job) {
  // A branch state written by an earlier attempt releases the branch again
  // (a no-op if it was). One that is unusable is reported; the branch stays
  // pending, and is branched off again if the watch still knows where (it is
  // exact and below the branch's eps_p), else released to start from a
  // ladder state or from step 0.
  for (const std::string& id : job.branches) {
    const PlannedJob* b = ctx.plan ? ctx.plan->find(id) : nullptr;
    if (!b) continue;
    const fs::path bp = branch_path(ctx.workdir, id);
    if (fs::exists(bp)) {
      if (!checkpoint::CheckpointSet(checkpoint_dir(ctx.workdir), id).list().empty())
        continue;  // started: it resumes on its own
      std::string why;
      try {
        const Checkpoint c = checkpoint::read_checkpoint(bp);
        why = branch_state_problem(c, *b);
        if (why.empty()) {
          ctx.sink->release_branch(id, job.id, c.system.step);
          continue;
        }
      } catch (const checkpoint::CheckpointError& e) {
        why = e.what();
      }
      ctx.sink->log_event(store::Level::warn,
                          "branch state " + bp.string() + " of " + id + " is unusable (" + why + ")", job.id);
    }
    pending_.push_back(b);
  }
  if (!watch_exact && !pending_.empty()) {
    // The watch was off for a while: where it passes an eps_p is unknown.
    for (const PlannedJob* b : pending_) ctx.sink->release_branch(b->id, job.id, -1);
    ctx.sink->log_event(store::Level::info,
                        "the watched bond strain is not known past step " + std::to_string(step) + ": " +
                            std::to_string(pending_.size()) +
                            " branch(es) released to start from a kept state or step 0",
                        job.id);
    pending_.clear();
  }
  // The ladder strains still ahead (a trunk only: a job with branches), up
  // to its largest branch's eps_p: the trunk watches and holds its state
  // until then anyway, so the ladder costs no more than its files.
  double ladder_top = 0.0;
  for (const std::string& id : job.branches)
    if (const PlannedJob* b = ctx.plan ? ctx.plan->find(id) : nullptr) ladder_top = std::max(ladder_top, b->eps_p);
  for (double l : strain_ladder)
    if (watch_exact && l < job.eps_p && l <= ladder_top && watched <= l) ladder_.push_back(l);
}

void Trunk::hold(const System& s, CheckpointExtra x) {
  if (!watching()) return;
  held_ = s;
  held_extra_ = std::move(x);
  held_watched_ = s.watched_bond_strain;
}

void Trunk::release(const System& s, bool at_end, const std::function<CheckpointExtra()>& values_now) {
  while (!ladder_.empty()) {
    const double l = ladder_.front();
    if (s.watched_bond_strain > l) {
      if (held_ && held_watched_ <= l) keep_for_ladder(l, *held_, held_extra_);
    } else if (at_end) {
      keep_for_ladder(l, s, values_now());  // the final state serves every strain from l on
      ladder_.clear();
      break;
    } else {
      break;
    }
    ladder_.erase(ladder_.begin());
  }
  while (!pending_.empty()) {
    const PlannedJob& b = *pending_.front();
    if (s.watched_bond_strain > b.eps_p) {
      if (held_ && held_watched_ <= b.eps_p) branch_off(b, *held_, held_extra_);
      else ctx_->sink->release_branch(b.id, job_->id, -1);  // no state to share: it runs from step 0
    } else if (at_end) {
      branch_off(b, s, values_now());
    } else {
      break;
    }
    pending_.erase(pending_.begin());
  }
  if (!watching()) held_.reset();
}

void Trunk::branch_off(const PlannedJob& b, const System& from, CheckpointExtra x) const {
  if (!ctx_->writes()) return;  // a group's leader alone hands it off
  // keeps the trunk's watched maximum: the branch checks it
  const Checkpoint c = branch_state(from, std::move(x), *ctx_->spec, b);
  if (!(extra_value(c.extra, "watched_bond_strain", INFINITY) <= b.eps_p)) {  // never a state past the branch point
    ctx_->sink->release_branch(b.id, job_->id, -1);
    return;
  }
  const fs::path bp = branch_path(ctx_->workdir, b.id);
  fs::create_directories(bp.parent_path());
  checkpoint::write_checkpoint(bp, c.system, c.extra);
  record_artifact(*ctx_->sink, store::ArtifactKind::branch, b.id, bp, NAN,
                  c.system.step);  // indexed before the branch may start
  ctx_->sink->release_branch(b.id, job_->id, c.system.step);
}

// A state for branches not planned yet: one that cannot be written (a
// full disk, say) costs those branches their shared start, not the trunk.
// Never a state whose watched maximum is above l or not exact.
void Trunk::keep_for_ladder(double l, const System& from, const CheckpointExtra& x) const {
  if (!ctx_->writes()) return;  // a group's leader alone keeps it
  const fs::path lp = ladder_path(ctx_->workdir, job_->id, l);
  if (!(extra_value(x, "watched_bond_strain", INFINITY) <= l) || extra_value(x, "watch_exact", 0) != 1) return;
  try {
    fs::create_directories(lp.parent_path());
    checkpoint::write_checkpoint(lp, from, x);  // the trunk's own model, and its watched maximum
    record_artifact(*ctx_->sink, store::ArtifactKind::ladder, job_->id, lp, NAN, from.step);
  } catch (const std::exception& e) {
    ctx_->sink->log_event(store::Level::warn,
                          "could not keep " + lp.string() + " for branches added later: " + e.what(), job_->id);
  }
}

}  // namespace gp::run
