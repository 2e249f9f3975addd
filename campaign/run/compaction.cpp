#include "campaign/run/compaction.hpp"

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <optional>
#include <stdexcept>

#include "campaign/run/build_job.hpp"
#include "campaign/run/state_files.hpp"
#include "core/backend/backend.hpp"
#include "core/integrate/explosion_guard.hpp"
#include "core/measure/packing_fraction.hpp"
#include "core/measure/thermo.hpp"

namespace gp::run {

namespace fs = std::filesystem;
using checkpoint::Checkpoint;
using checkpoint::CheckpointExtra;

namespace {

const double nan = std::numeric_limits<double>::quiet_NaN();

int checkpoints_written = 0;  // by this process, for the kill hook

// The schedule as the Deformation runs it, from spec segment `from` on,
// which starts at per-edge strain `strain`: until_strain segments as they are
// (skipped if `strain` is past them), for_strain segments ending at their
// start + for_strain, up to the first segment whose end the rows judge (an
// until_phi segment, or an adaptive one), open-ended until a row ends it.
// Returns the index of that pending segment, or -1; *end is the strain at
// which an adaptive pending segment ends (infinity: at its until_phi or the
// stop). An adaptive segment starts at the rate before it within its bounds
// (rate_min when it is the first).
int extend_schedule(const campaign::ProtocolSpec& p, std::vector<RateSegment>& segs, std::size_t from, double strain,
                    double* end) {
  *end = INFINITY;
  for (std::size_t i = from; i < p.schedule.size(); ++i) {
    const campaign::RateStep& r = p.schedule[i];
    if (r.adaptive) {
      const double e = r.end_strain(strain);
      if (!(e > strain)) continue;  // until_strain already passed
      const AdaptiveRate& a = *r.adaptive;
      segs.push_back({segs.empty() ? a.rate_min : std::clamp(segs.back().rate, a.rate_min, a.rate_max)});
      *end = e;
      return int(i);
    }
    if (r.has_until_strain() || r.has_for_strain()) {
      const double e = r.end_strain(strain);
      if (e > strain) segs.push_back({r.rate, e});
      strain = e;
    } else if (r.has_until_phi()) {
      segs.push_back({r.rate});
      return int(i);
    } else {
      segs.push_back({r.rate});
      return -1;
    }
  }
  // past the last segment: its rate goes on (an adaptive one's as it was last set)
  if (segs.empty() || std::isfinite(segs.back().until_strain)) {
    const campaign::RateStep& last = p.schedule.back();
    segs.push_back({!last.adaptive ? last.rate : segs.empty() ? last.adaptive->rate_min : segs.back().rate});
  }
  return -1;
}

store::TimeseriesRow make_row(const Thermo& th, double strain, const PhiResult& phi) {
  store::TimeseriesRow r;
  r.step = th.step;
  r.time = th.time;
  r.strain = strain;
  r.phi = phi.phi;
  r.phi_err = phi.phi_err;
  r.phi_points = std::int64_t(phi.points);
  r.pressure = th.pressure;
  for (int k = 0; k < 6; ++k) r.p[k] = th.stress.v[k];
  r.e_kinetic = th.e_kinetic;
  r.e_bond = th.e_bond;
  r.e_contact = th.e_contact;
  r.contacts = std::int64_t(th.contacts);
  r.frac_plastic = th.frac_plastic;
  r.max_strain = th.max_strain;
  return r;
}

bool finite(const Thermo& t) {
  return std::isfinite(t.pressure) && std::isfinite(t.e_kinetic) && std::isfinite(t.e_bond) &&
         std::isfinite(t.e_contact);
}

// The scene a compaction starts from at step 0. A missing or damaged scene
// file (or one of another scene) is rebuilt from its build job, which is
// deterministic from the seed.
System load_scene(const JobContext& ctx, const campaign::PlannedJob& job) {
  const fs::path p = scene_path(ctx.workdir, job.parent);
  const campaign::PlannedJob* build = ctx.plan ? ctx.plan->find(job.parent) : nullptr;
  std::string why;
  try {
    Checkpoint c = checkpoint::read_checkpoint(p);
    if (!build || c.extra.job_params == build->canonical) return std::move(c.system);
    why = "it holds another scene";
  } catch (const checkpoint::CheckpointError& e) {
    if (!build || !ctx.writes()) throw;  // a group's leader, first, rebuilds it (Compaction::run)
    why = e.what();
  }
  ctx.sink->log_event(store::Level::warn, "scene file " + p.string() + " is unusable (" + why + "); rebuilding it",
                      job.id);
  run_build(ctx, *build);
  return checkpoint::read_checkpoint(p).system;
}

std::vector<double> sorted_targets(const campaign::Variant& var, const campaign::PlannedJob& job) {
  std::vector<double> targets = job.targets.empty() ? var.measure.targets : job.targets;
  std::sort(targets.begin(), targets.end());
  return targets;
}

}  // namespace

JobOutcome run_compaction(const JobContext& ctx, const campaign::PlannedJob& job, TargetRecompute* rc) {
  return Compaction(ctx, job, rc).run();
}

Compaction::Compaction(const JobContext& ctx, const campaign::PlannedJob& job, TargetRecompute* rc)
    : ctx_(ctx),
      job_(job),
      group_(rc ? nullptr : ctx.group),
      writes_(ctx.writes()),
      spec_(*ctx.spec),
      prot_(spec_.variants.at(job.variant).protocol),
      rc_(rc),
      targets_(sorted_targets(spec_.variants.at(job.variant), job)),
      cj_(campaign::compaction_job(spec_, job.variant, job.seed, job.eps_p)),
      set_(checkpoint_dir(ctx.workdir), job.id),
      kill_(rc ? KillHook{} : kill_hook()),
      next_strain_ckpt_(std::isfinite(spec_.checkpoint.every_strain) ? spec_.checkpoint.every_strain : INFINITY),
      progress_(job.id, ctx.rank) {
  integ_.dt = prot_.dt;
  if (group_) integ_.backend = &group_->backend();
}

template <class F>
void Compaction::together(F&& f) {
  if (!group_) {
    f();
    return;
  }
  std::string err;
  try {
    f();
  } catch (const std::exception& e) {
    err = e.what();
    if (err.empty()) err = "unknown error";
  }
  err = group_->first_error(err);
  if (!err.empty()) throw std::runtime_error(err);
}

Compaction::KillHook Compaction::kill_hook() {
  KillHook k;
  if (const char* e = std::getenv("GRAINPRESS_TEST_KILL_AT")) {
    std::string s = e;
    if (const auto at = s.find('@'); at != std::string::npos) {
      k.job = s.substr(at + 1);
      s.resize(at);
    }
    if (s.rfind("step:", 0) == 0) k.step = std::stoll(s.substr(5));
    else if (s.rfind("checkpoint", 0) == 0) k.checkpoint = s.size() > 11 ? std::stoi(s.substr(11)) : 1;
  }
  return k;
}

JobOutcome Compaction::run() {
  Start how = Start::scene;
  const auto begin = [&] {
    how = start();
    // Trunk of shared trajectories: the branches not yet released and the
    // ladder strains ahead (a recomputation hands nothing off).
    trunk_ = rc_ ? Trunk() : Trunk(ctx_, job_, watched_, watch_exact_, s_.step);
  };
  if (group_) {
    // The leader first (it may rebuild a scene, mark a damaged checkpoint,
    // share a trunk's targets), then the others read the same files.
    together([&] {
      if (writes_) begin();
    });
    together([&] {
      if (!writes_) begin();
    });
  } else {
    begin();
  }
  s_.watch_bond_strain = trunk_.watching();
  s_.watched_bond_strain = watched_;
  watch_exact_ = watch_exact_ && s_.watch_bond_strain;
  last_ckpt_ = std::chrono::steady_clock::now();

  if (how == Start::branched) {
    together([&] { checkpoint_now(); });  // the branch's own first checkpoint: later resumes start here
  } else if (how == Start::scene) {
    integ_.setup(s_);
    together([&] {
      take_row(compute_forces(s_, true));  // same forces again (deterministic), with the tally
      if (!finished_) checkpoint_now();    // step 0: a resume never rebuilds the start
    });
  }
  together([&] {
    release(false);
    hold();
  });
  if (!run_stretches()) {
    if (writes_)
      progress_.finish("interrupted at step " + std::to_string(s_.step) +
                       (rc_ ? " (recomputing a target state: the next run starts it again)" : ", checkpoint written"));
    out_.status = store::JobStatus::interrupted;
    return out_;
  }
  together([&] {
    release(true);
    flush();
  });
  if (!rc_ && next_target_ < targets_.size())
    ctx_.sink->log_event(store::Level::warn,
                         "stopped before reaching target phi " + std::to_string(targets_[next_target_]), job_.id);
  if (writes_) progress_.finish("done at step " + std::to_string(s_.step) + ", phi " + std::to_string(last_phi_));
  return out_;
}

// ---------------------------------------------------------------- resume or start
Compaction::Start Compaction::start() {
  auto latest = set_.latest_good([&](const Checkpoint& c) {
    // a recomputation: only a checkpoint before the target's row (its step unknown: none, from step 0)
    return c.extra.job_params == job_.canonical &&
           (!rc_ || (rc_->before_step >= 0 && c.system.step < rc_->before_step));
  });
  for (const auto& rej : latest.rejected) {
    ctx_.sink->log_event(
        store::Level::warn,
        "checkpoint " + rej.path.string() + " is damaged (" + rej.reason + "); falling back to an older one", job_.id);
    for (const auto& e : set_.list())
      if (e.path == rej.path) ctx_.sink->mark_checkpoint_bad(job_.id, e.step);
  }
  // A branch of a shared trajectory with no checkpoint of its own starts from
  // the state its trunk left for it, or from one it kept (trunk.hpp).
  std::optional<Checkpoint> branch_start;
  if (!rc_ && !latest.found()) branch_start = find_branch_start(ctx_, job_);
  if (latest.found()) {
    restore(*latest.checkpoint);
    if (rc_) {
      ctx_.sink->log_event(store::Level::info,
                           "recomputing the state at target phi " + std::to_string(rc_->target) +
                               " from the checkpoint at step " + std::to_string(s_.step),
                           job_.id);
    } else {
      ctx_.sink->rewind_job(job_.id, s_.step);
      // recorded again: a kill between its write and its record left it out of the index
      record_artifact(*ctx_.sink, store::ArtifactKind::checkpoint, job_.id, latest.path, nan, s_.step);
      ctx_.sink->log_event(store::Level::info,
                           "resumed from checkpoint at step " + std::to_string(s_.step) +
                               (latest.rejected.empty() ? "" : " (fell back past a damaged one)"),
                           job_.id);
      report_passed();
    }
    return Start::resumed;
  }
  if (branch_start) {
    restore(*branch_start);
    ctx_.sink->share_trunk_rows(job_.trunk, job_.id, s_.step);
    // The targets the trunk wrote before the branch step: its files with this
    // job's model. One that cannot be read is left out (and reported): this
    // job's measurement of it recomputes it (run_measurement).
    std::vector<double> behind;
    for (std::size_t t = 0; t < next_target_; ++t)
      if (written_.count(targets_[t])) behind.push_back(targets_[t]);
    if (writes_) share_trunk_targets(ctx_, job_, behind);
    report_passed();
    ctx_.sink->log_event(store::Level::info,
                         "branched off " + job_.trunk + " at step " + std::to_string(s_.step) + " (shared trajectory)",
                         job_.id);
    return Start::branched;
  }
  s_ = load_scene(ctx_, job_);
  s_.effects = cj_.effects;
  s_.model = cj_.model;
  s_.contacts.skin = prot_.skin;
  s_.contacts.invalidate();
  s_.forces_current = false;
  integ_.deformation.reference = s_.box;
  integ_.deformation.t_reference = s_.time;
  std::vector<RateSegment> segs;
  phi_segment_ = extend_schedule(prot_, segs, 0, 0.0, &pending_end_);
  integ_.deformation.compaction = StrainSchedule(segs);
  if (!rc_) ctx_.sink->rewind_job(job_.id, -1);
  else
    ctx_.sink->log_event(store::Level::info,
                         "recomputing the state at target phi " + std::to_string(rc_->target) + " from step 0",
                         job_.id);
  return Start::scene;
}

void Compaction::restore(Checkpoint& c) {
  s_ = std::move(c.system);
  integ_.deformation = c.extra.deformation;
  phi_segment_ = int(extra_value(c.extra, "phi_segment", -1));
  pending_end_ = extra_value(c.extra, "pending_end_strain", INFINITY);  // absent before adaptive segments: none
  next_strain_ckpt_ = extra_value(c.extra, "next_strain_checkpoint", next_strain_ckpt_);
  finished_ = extra_value(c.extra, "finished", 0) != 0;
  last_phi_ = extra_value(c.extra, "phi", nan);
  watched_ = extra_value(c.extra, "watched_bond_strain", 0.0);
  // Before issue 25 the value was stored only while watching, which was exact.
  watch_exact_ = extra_value(c.extra, "watch_exact", c.extra.values.count("watched_bond_strain") ? 1 : 0) == 1;
  max_strain_hist_ = c.extra.max_bond_strain;
  written_.clear();
  for (const auto& [key, step] : c.extra.values)
    if (key.rfind("target_written:", 0) == 0) written_[std::strtod(key.c_str() + 15, nullptr)] = std::int64_t(step);
  if (c.extra.values.count("phi_max")) {
    phi_max_ = c.extra.values.at("phi_max");
  } else {
    // Before issue 25: an index into the target list of that run (assumed unchanged).
    const auto k = std::min(targets_.size(), std::size_t(extra_value(c.extra, "next_target", 0)));
    phi_max_ = k > 0 ? targets_[k - 1] : -INFINITY;
    for (std::size_t t = 0; t < k; ++t) written_.emplace(targets_[t], -1);
  }
  next_target_ = std::size_t(std::upper_bound(targets_.begin(), targets_.end(), phi_max_) - targets_.begin());
}

// Targets behind the restored position that have no state: added to the
// campaign after this compaction had passed them. Their measurements fail
// and say so (run_measurement); they are never given another phi's state.
void Compaction::report_passed() const {
  for (std::size_t t = 0; t < next_target_; ++t)
    if (!written_.count(targets_[t]))
      ctx_.sink->log_event(store::Level::warn,
                           "target phi " + std::to_string(targets_[t]) +
                               " was added after this compaction had passed it (largest phi so far " +
                               std::to_string(phi_max_) + "): it has no state there",
                           job_.id);
}

// ---------------------------------------------------------------- a row
// phi of the state as it is; in a group each rank counts its share of the
// points and the group adds the counts, one process's bits at 1/K the work
PhiResult Compaction::row_phi(const PhiOptions& po) const {
  if (!group_ || group_->size() == 1) return measure_phi(s_, po);
  PhiCounts c = count_phi(s_, po, group_->rank(), group_->size());
  group_->sum(c.hits);
  return phi_from_counts(c, po);
}

void Compaction::take_row(const ForceTally& tally) {
  const Thermo th = measure_thermo(s_, tally);
  if (!finite(th))
    throw std::runtime_error("the state became non-finite at step " + std::to_string(s_.step) +
                             " (timestep too large or rate too fast?)");
  PhiOptions po;
  po.points = tracking_points;
  po.seed = tracking_seed(job_.trajectory.empty() ? job_.id : job_.trajectory, s_.step);
  const PhiResult tracked = row_phi(po);
  // Near a phi this row judges, the thresholds are judged on a phi of many
  // more points (an unbiased crossing: jobs.cpp, "phi near a threshold");
  // the row keeps the tracked phi, so the rows never depend on the targets.
  const auto near = [&](double threshold) {
    return threshold == threshold && tracked.phi >= threshold - near_sigmas * tracked.phi_err;
  };
  PhiResult judged = tracked;
  if ((next_target_ < targets_.size() && near(targets_[next_target_])) ||
      (phi_segment_ >= 0 && near(prot_.schedule[std::size_t(phi_segment_)].until_phi)) ||
      (prot_.stop.has_phi() && near(prot_.stop.phi))) {
    po.points = near_threshold_points;
    po.seed = near_threshold_seed(po.seed);
    judged = row_phi(po);
  }
  const double phi = judged.phi;
  last_phi_ = tracked.phi;
  const double strain = integ_.deformation.strain_at(s_.time);
  max_strain_hist_ = std::max(max_strain_hist_, th.max_strain);
  phi_max_ = std::max(phi_max_, phi);
  rows_.push_back(make_row(th, strain, tracked));
  // The pending segment: ends at this row (its until_phi, or an adaptive
  // segment's end strain), or, adaptive, sets the rate of the steps ahead
  // from this row's pressure and density.
  if (phi_segment_ >= 0) {
    const campaign::RateStep& r = prot_.schedule[std::size_t(phi_segment_)];
    if ((r.has_until_phi() && phi >= r.until_phi) || strain >= pending_end_) {
      if (!rc_)
        ctx_.sink->log_event(store::Level::info,
                             "schedule segment " + std::to_string(phi_segment_) + " ends at step " +
                                 std::to_string(s_.step) + ": phi " + std::to_string(judged.phi) + " +- " +
                                 std::to_string(judged.phi_err) + " from " + std::to_string(judged.points) +
                                 " points, strain " + std::to_string(strain),
                             job_.id);
      std::vector<RateSegment> segs = integ_.deformation.compaction.segments();
      segs.back().until_strain = strain;
      phi_segment_ = extend_schedule(prot_, segs, std::size_t(phi_segment_) + 1, strain, &pending_end_);
      integ_.deformation.compaction = StrainSchedule(segs);
    }
    if (phi_segment_ >= 0 && prot_.schedule[std::size_t(phi_segment_)].adaptive) {
      const AdaptiveRate& a = *prot_.schedule[std::size_t(phi_segment_)].adaptive;
      const double now = integ_.deformation.compaction.segments().back().rate;
      integ_.deformation.change_rate(s_.time, a.next(now, th.pressure, mass_density(s_), s_.model.d));
    }
  }
  // the rate of the step after this row
  rows_.back().rate = integ_.deformation.rate_at(s_.time + 0.5 * prot_.dt);
  while (next_target_ < targets_.size() && phi >= targets_[next_target_]) {
    const double t = targets_[next_target_];
    written_[t] = s_.step;
    if (!rc_)
      ctx_.sink->log_event(store::Level::info,
                           "target phi " + std::to_string(t) + " crossed at step " + std::to_string(s_.step) +
                               ": phi " + std::to_string(judged.phi) + " +- " + std::to_string(judged.phi_err) +
                               " from " + std::to_string(judged.points) + " points (tracked " +
                               std::to_string(tracked.phi) + ")",
                           job_.id);
    ++next_target_;
    if (rc_) {
      if (t != rc_->target) continue;
      write_replacing(ctx_, rc_->out, s_, extra_now());
      record_artifact(*ctx_.sink, store::ArtifactKind::target, job_.id, rc_->out, t, s_.step);
      rc_->written = true;
      finished_ = true;
    } else if (writes_) {
      flush();
      const fs::path tp = target_path(ctx_.workdir, job_.id, t);
      fs::create_directories(tp.parent_path());
      checkpoint::write_checkpoint(tp, s_, extra_now());
      record_artifact(*ctx_.sink, store::ArtifactKind::target, job_.id, tp, t, s_.step);
    }
  }
  const campaign::StopSpec& st = prot_.stop;
  if ((st.has_phi() && phi >= st.phi) || (st.has_pressure() && th.pressure / e_eff() >= st.pressure) ||
      (st.has_volumetric_strain() && 3.0 * strain >= st.volumetric_strain))
    finished_ = true;
  if (writes_)
    progress_.update(s_.step, tracked.phi, th.pressure / e_eff(),
                     integ_.deformation.compaction.rate_at(s_.time - integ_.deformation.t_reference), prot_.dt,
                     next_target_ < targets_.size() ? targets_[next_target_] : nan, strain, st);
}

void Compaction::flush() {
  if (!rc_) ctx_.sink->append_timeseries(job_.id, rows_);
  rows_.clear();
}

// ---------------------------------------------------------------- checkpoint
CheckpointExtra Compaction::extra_now() const {
  CheckpointExtra x;
  x.job_params = job_.canonical;
  x.deformation = integ_.deformation;
  x.rng_state = "none: phi samples are seeded from (job, step)";
  x.max_bond_strain = max_strain_hist_;
  x.values["phi_segment"] = phi_segment_;
  x.values["pending_end_strain"] = pending_end_;
  x.values["next_strain_checkpoint"] = next_strain_ckpt_;
  x.values["finished"] = finished_ ? 1 : 0;
  x.values["phi"] = last_phi_;
  // Always (issue 25): the watched maximum, and whether it is exact.
  x.values["watched_bond_strain"] = s_.watched_bond_strain;
  x.values["watch_exact"] = watch_exact_ ? 1 : 0;
  // The targets by value: the largest phi so far, the one ahead, the ones written.
  x.values["phi_max"] = phi_max_;
  x.values["heading_target"] = next_target_ < targets_.size() ? targets_[next_target_] : INFINITY;
  for (const auto& [t, step] : written_) x.values[target_key(t)] = double(step);
  return x;
}

void Compaction::checkpoint_now() {
  if (rc_) return;  // a recomputation stores nothing but its target
  release(false);
  hold();
  flush();
  const CheckpointExtra x = extra_now();
  if (!writes_) return;  // a group's leader alone writes it
  if (kill_.checkpoint > 0 && ++checkpoints_written == kill_.checkpoint) {
    // Test hook: a kill half-way through the write.
    const fs::path tmp = set_.path_for(s_.step).string() + ".tmp";
    checkpoint::write_checkpoint(tmp, s_, x);
    fs::resize_file(tmp, fs::file_size(tmp) / 2);
    std::raise(SIGKILL);
  }
  const fs::path p = set_.write(s_, x);
  store::CheckpointRow row;
  row.job_id = job_.id;
  row.step = s_.step;
  row.time = s_.time;
  row.strain = integ_.deformation.strain_at(s_.time);
  row.max_strain = max_strain_hist_;
  row.path = fs::absolute(p).string();
  ctx_.sink->insert_checkpoint(row);
  record_artifact(*ctx_.sink, store::ArtifactKind::checkpoint, job_.id, p, nan, s_.step);
  // the files pruned (older checkpoints, stale temporaries) leave the index
  for (const fs::path& gone : set_.prune(std::size_t(std::max(1, spec_.checkpoint.keep))))
    ctx_.sink->remove_artifact(fs::absolute(gone).string());
  last_ckpt_ = std::chrono::steady_clock::now();
}

// ---------------------------------------------------------------- hand-off
// Releases the branches and keeps the ladder states the watch has passed
// (all, at the end: trunk.hpp); the watch ends with the last of them.
void Compaction::release(bool at_end) {
  if (!trunk_.watching()) return;
  // the trunk's rows up to here are in the database before a branch copies them
  if (trunk_.has_pending()) flush();
  trunk_.release(s_, at_end, [this] { return extra_now(); });
  if (!trunk_.watching()) {
    s_.watch_bond_strain = false;
    watch_exact_ = false;
  }
}

void Compaction::hold() { trunk_.hold(s_, extra_now()); }

// ---------------------------------------------------------------- the steps
bool Compaction::run_stretches() {
  const std::size_t n = s_.size();
  const std::int64_t every = std::max<std::int64_t>(1, prot_.thermo_every);
  const ExplosionGuard guard(s_);
  // Steps run in stretches that end where something looks at the state: a
  // row, the kill hook's step, the step whose strain reaches the next strain
  // checkpoint, and at most max_stretch steps (so a stop signal or a
  // checkpoint due by the clock waits no longer than that). Within a stretch
  // Integrator::run joins each step's end to the next one's start, with the
  // bits of stepping one at a time and the guard judging every step.
  const std::int64_t max_stretch =
      std::clamp<std::int64_t>(std::int64_t(5e7 / double(std::max<std::size_t>(n, 1))), 4, 64);
  integ_.setup(s_);  // the clock's origin, which the strain of the steps ahead is computed from
  auto strain_after = [&](std::int64_t step) {
    return integ_.deformation.strain_at(s_.time_origin + double(step - s_.step_origin) * integ_.dt);
  };
  const bool kill_here = kill_.job.empty() || kill_.job == job_.id;
  while (!finished_) {
    std::int64_t k = std::min(every - s_.step % every, max_stretch);
    if (kill_.step > s_.step && kill_here) k = std::min(k, kill_.step - s_.step);
    for (std::int64_t j = 1; j < k; ++j)
      if (strain_after(s_.step + j) >= next_strain_ckpt_) {
        k = j;
        break;
      }
    if (group_) k = group_->leader_says(int(k));  // the kill hook's step is the leader's (its environment)
    const bool want = (s_.step + k) % every == 0;
    // throws InstabilityError at the step the guard objects to, before it reaches a row or a checkpoint
    const ForceTally tally = integ_.run(s_, k, &guard, want);  // tallied only for a row
    out_.particle_steps += std::int64_t(n) * k;
    bool due = false, stop = false;
    together([&] {
      if (want) {
        take_row(tally);
        release(false);
        hold();
      }
      if (kill_.step >= 0 && s_.step == kill_.step && kill_here && writes_) {
        flush();
        std::raise(SIGKILL);
      }
      stop = *ctx_.stop != 0;
      due = stop || finished_;
      const double strain = integ_.deformation.strain_at(s_.time);
      if (strain >= next_strain_ckpt_) {
        while (next_strain_ckpt_ <= strain) next_strain_ckpt_ += spec_.checkpoint.every_strain;
        due = true;
      }
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - last_ckpt_).count() >=
          spec_.checkpoint.every_seconds)
        due = true;
    });
    if (group_) {
      // the leader's clock and signal decide for the group (a checkpoint
      // is a snapshot: the others only follow its hand-off and flush)
      const int said = group_->leader_says(int(due) | int(stop) << 1);
      due = said & 1;
      stop = said & 2;
    }
    if (due) together([&] { checkpoint_now(); });
    if (stop && !finished_) return false;
  }
  return true;
}

}  // namespace gp::run
