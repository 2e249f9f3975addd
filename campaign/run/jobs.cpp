// The jobs of a campaign.
//
// Decisions (issue 4):
//  - build: the scene is built by core/build, spatially sorted, its clock
//    reset to step 0, and saved as a checkpoint <workdir>/scenes/<id>.h5 (the
//    exact bits, r0 included). A scene file that reads back is reused.
//    grains.smooth = false and grains.jamming_expansion are not options of
//    the builders yet: the builder always smooths and expands until no two
//    grains touch (a warning event says so when they differ from defaults).
//  - compact: starts from the scene (effects, model with eps_p and skin of
//    the variant set, forces computed once) or resumes from the newest
//    checkpoint that reads back and belongs to the same canonical job.
//    A resume never recomputes forces (System::forces_current) and first
//    drops the time-series rows after the checkpoint's step, so the rows
//    end identical to an uninterrupted run. Every thermo_every steps (and at
//    step 0) a row: thermo, and phi from tracking_points random points seeded
//    from (job, step). The stop conditions, until_phi segment ends and the
//    targets are judged on those rows (never between them), so they fall on
//    the same steps in any run. A segment ending at until_phi is turned into
//    an until_strain segment at the strain of the row that crossed it, the
//    for_strain segments after it (up to the next until_phi) into until_strain
//    segments ending at that strain plus their lengths, and the schedule so
//    resolved is part of the checkpointed Deformation (a resume never
//    resolves a segment again).
//  - checkpoints: on policy (every_seconds of wall time since the last one in
//    this attempt, and each time the strain passes a multiple of every_strain),
//    on a signal, and at the end; a checkpoint is a snapshot and never
//    changes the state, so wall-clock checkpoints leave the trajectory's bits
//    alone. At each target a separate file <workdir>/targets/<id>.phi<t>.h5
//    (never pruned) that the measurement job reads. The running max of
//    |bond strain| (issue 7) is taken over the rows.
//  - measure: phi with the campaign's points and sampler (seed from the
//    measurement's id), pressure of the state, moduli, bond-strain statistics
//    (always: they give the row's frac_plastic and moments; the histogram
//    rows only when asked), a LAMMPS dump when asked. Rows are keyed by the
//    compaction's id and the target. A target the compaction never reached
//    (its stop came first), or passed before the target was added, fails
//    the measurement with that message (issue 25, below).
//  - Shared trajectories (issue 7; which jobs share is decided in plan.hpp).
//    The trunk switches on System::watch_bond_strain and keeps, at every row
//    and before every checkpoint, an in-memory copy of its state (`held`).
//    When the watched maximum passes a branch's eps_p, the held copy (whose
//    maximum was still <= that eps_p) is written, with the branch's model and
//    canonical string, to <workdir>/branches/<branch id>.h5 and the branch is
//    released (waiting -> pending). Branches whose eps_p the trunk never
//    reaches start from its final state. So a branch point lies at most one
//    row (thermo_every steps) before the step where the branch's eps_p is
//    first exceeded. A branch without checkpoints of its own starts from its
//    branch file: its rows up to the branch step are copied from the trunk
//    (marked shared_from), the target files the trunk wrote before that step
//    are copied with the branch's model (one unreadable is left to its
//    measurement to recompute), and it runs on as if resumed. The
//    bits are those of a run from step 0 because no bond of the branch can
//    have yielded before (core/forces/bond_loop.hpp, the Watch switch).
//    For branches not planned yet the trunk also keeps, for each strain of
//    a ladder up to its largest branch's eps_p (strain_ladder: 1e-3, 3e-3,
//    ..., 0.3), its last row's state whose watched maximum was at most that
//    strain, in <workdir>/branches/<trunk id>.strain<s>.h5 (the trunk
//    watches and holds states until then anyway). A branch with no branch file of its
//    own (added to the sweep after its trunk finished, or whose trunk
//    failed) starts from the state of the largest ladder strain <= its
//    eps_p, in the same way; with none, it runs from step 0.
//  - Nothing silently wrong after a fault (issue 25):
//    * Every checkpoint holds the watched maximum and whether it is exact
//      (watch_exact: the watch has been on at every force call since step
//      0). A resume restores both, so a trunk that stopped watching (its
//      branches released, its ladder kept) does not start again from 0 and
//      never rewrites a kept state. A branch or ladder state is written only
//      with an exact watched maximum <= its eps_p (strain), keeps that value,
//      and is checked for it when read; ladder files without watch_exact
//      (kept before this) are not used. A resumed trunk whose watch is not
//      exact releases its pending branches to start from a kept state or
//      step 0.
//    * A branch state that is damaged (or not the branch's, or past its
//      eps_p) is reported by the trunk and by the branch (a warn event
//      naming the file and why) and not used: the trunk branches it off
//      again if its exact watch is still below the eps_p, else the branch
//      starts from the largest valid ladder state below its eps_p or from
//      step 0, never from a later trunk state.
//    * Targets by value: the checkpoint holds phi_max (the largest tracked
//      phi of any row so far), the target it is heading for, and each
//      target written with the step of its row (target_written:<phi>). On
//      resume next_target = the number of targets <= phi_max, whatever the
//      list is now; a target <= phi_max that was not written (added after
//      the compaction passed it) has no state: reported, and its
//      measurement fails saying so. The schedule position (phi_segment,
//      the resolved schedule, next_strain_checkpoint) needs no such care: the
//      schedule, stop and thermo_every are in the compaction's canonical
//      string, so a changed schedule is another job (a changed every_strain
//      only moves checkpoints, which leave the bits alone).
//    * A target state that is missing or damaged (or whose step is not the
//      one its compaction recorded) is recomputed by its measurement: the
//      compaction runs again (TargetRecompute) from its newest checkpoint
//      before the target's row, or from step 0, storing nothing but that
//      target file (same bits: the trajectory is deterministic), then it is
//      measured. No job is reopened, so it needs nothing of the scheduler.
//    * A scene file that is missing or damaged when a compaction starts from
//      it is rebuilt by the build job's code (deterministic from the seed:
//      the same bits). Scene and recomputed target files are written under
//      a name of the writing process and renamed, as two MPI ranks may do it
//      at once.
//  - Explosions (core/integrate/explosion_guard.hpp): every step of a
//    compaction is checked before anything of it is stored; an unstable run
//    fails the job with the guard's message (what moved, the likely cause,
//    what to change) and leaves the checkpoints as they were, the last good
//    one included. A retry resumes there and fails the same way, so the
//    message is what the user sees.
//  - Build and measurement jobs are not interruptible (a signal is honoured
//    once they finish); compactions stop within one step.
//  - Testing hook: GRAINPRESS_TEST_KILL_AT=step:N raises SIGKILL after step N
//    (rows up to N committed, no checkpoint); step:N@ID only in job ID; =checkpoint[:K] kills the
//    process half-way through writing its K-th checkpoint (default 1st),
//    leaving a truncated "<file>.tmp" as a real kill would.
#include "campaign/run/jobs.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <csignal>
#include <cstdlib>
#include <optional>

#include "campaign/checkpoint/checkpoint_set.hpp"
#include "campaign/run/build_job.hpp"
#include "campaign/run/compaction.hpp"
#include "campaign/run/measure_job.hpp"
#include "campaign/run/progress.hpp"
#include "campaign/run/state_files.hpp"
#include "campaign/run/trunk.hpp"
#include "core/forces/forces.hpp"
#include "core/integrate/explosion_guard.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/measure/packing_fraction.hpp"
#include "core/measure/thermo.hpp"

namespace gp::run {

namespace fs = std::filesystem;
using campaign::PlannedJob;
using checkpoint::Checkpoint;
using checkpoint::CheckpointExtra;
using checkpoint::CheckpointSet;

fs::path scene_path(const fs::path& w, const std::string& id) { return w / "scenes" / (id + ".h5"); }
fs::path checkpoint_dir(const fs::path& w) { return w / "checkpoints"; }
fs::path target_path(const fs::path& w, const std::string& id, double t) {
  return w / "targets" / campaign::target_file_name(id, t);
}
fs::path branch_path(const fs::path& w, const std::string& id) { return w / "branches" / (id + ".h5"); }
fs::path snapshot_path(const fs::path& w, const std::string& id, double t) {
  fs::path p = w / "snapshots" / campaign::target_file_name(id, t);
  p.replace_extension(".dump");
  return p;
}

std::uint64_t tracking_seed(const std::string& job_id, std::int64_t step) {
  return campaign::fnv1a64(job_id) ^ (std::uint64_t(step) * 0x9E3779B97F4A7C15ull);
}

namespace {

const double nan = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------- test hooks
struct KillAt {
  std::int64_t step = -1;
  int checkpoint = 0;  // kill during the K-th checkpoint write (0: never)
  std::string job;     // only in this job (empty: any)
};
KillAt kill_at() {
  KillAt k;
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

// ---------------------------------------------------------------- compaction
// The schedule as the Deformation runs it, from spec segment `from` on,
// which starts at per-edge strain `strain`: until_strain segments as they are
// (skipped if `strain` is past them), for_strain segments ending at their
// start + for_strain, up to the first until_phi segment, open-ended until its
// row crosses it. Returns the index of that pending segment, or -1.
int extend_schedule(const campaign::ProtocolSpec& p, std::vector<RateSegment>& segs, std::size_t from, double strain) {
  for (std::size_t i = from; i < p.schedule.size(); ++i) {
    const campaign::RateStep& r = p.schedule[i];
    if (r.has_until_strain() || r.has_for_strain()) {
      const double end = r.end_strain(strain);
      if (end > strain) segs.push_back({r.rate, end});
      strain = end;
    } else if (r.has_until_phi()) {
      segs.push_back({r.rate});
      return int(i);
    } else {
      segs.push_back({r.rate});
      return -1;
    }
  }
  if (segs.empty() || std::isfinite(segs.back().until_strain)) segs.push_back({p.schedule.back().rate});
  return -1;
}

store::TimeseriesRow make_row(const Thermo& th, double strain, double phi) {
  store::TimeseriesRow r;
  r.step = th.step;
  r.time = th.time;
  r.strain = strain;
  r.phi = phi;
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
  return std::isfinite(t.pressure) && std::isfinite(t.e_kinetic) && std::isfinite(t.e_bond) && std::isfinite(t.e_contact);
}

// The scene a compaction starts from at step 0. A missing or damaged scene
// file (or one of another scene) is rebuilt from its build job, which is
// deterministic from the seed.
System load_scene(const JobContext& ctx, const PlannedJob& job) {
  const fs::path p = scene_path(ctx.workdir, job.parent);
  const PlannedJob* build = ctx.plan ? ctx.plan->find(job.parent) : nullptr;
  std::string why;
  try {
    Checkpoint c = checkpoint::read_checkpoint(p);
    if (!build || c.extra.job_params == build->canonical) return std::move(c.system);
    why = "it holds another scene";
  } catch (const checkpoint::CheckpointError& e) {
    if (!build) throw;
    why = e.what();
  }
  ctx.sink->log_event(store::Level::warn, "scene file " + p.string() + " is unusable (" + why + "); rebuilding it", job.id);
  run_build(ctx, *build);
  return checkpoint::read_checkpoint(p).system;
}

}  // namespace

JobOutcome run_compaction(const JobContext& ctx, const PlannedJob& job, TargetRecompute* rc) {
  const campaign::CampaignSpec& spec = *ctx.spec;
  const campaign::Variant& var = spec.variants.at(job.variant);
  const campaign::ProtocolSpec& prot = var.protocol;
  std::vector<double> targets = job.targets.empty() ? var.measure.targets : job.targets;
  std::sort(targets.begin(), targets.end());
  const campaign::CompactionJob cj = campaign::compaction_job(spec, job.variant, job.seed, job.eps_p);
  CheckpointSet set(checkpoint_dir(ctx.workdir), job.id);
  const KillAt kill = rc ? KillAt{} : kill_at();
  static int checkpoints_written = 0;  // this process, for the kill hook

  System s;
  Integrator integ;
  integ.dt = prot.dt;
  // Job state beside the System, all in the checkpoint's values.
  int phi_segment = -1;       // spec index of the pending until_phi segment
  // Targets by value, never by index (the list may change between runs):
  // the largest tracked phi of any row so far decides which targets are
  // behind (next_target = how many are <= it), and `written` which of those
  // have a state (target value -> the step of the row that crossed it).
  std::size_t next_target = 0;
  double phi_max = -INFINITY;
  std::map<double, std::int64_t> written;
  // The watched maximum is exact (covers every force call since step 0)
  // while the watch has never been off; only then may states be kept for
  // branches by it.
  bool watch_exact = true;
  double next_strain_ckpt = std::isfinite(spec.checkpoint.every_strain) ? spec.checkpoint.every_strain : INFINITY;
  double max_strain_hist = 0.0;
  bool finished = false;
  double last_phi = nan;

  auto latest = set.latest_good([&](const Checkpoint& c) {
    // a recomputation: only a checkpoint before the target's row (its step unknown: none, from step 0)
    return c.extra.job_params == job.canonical && (!rc || (rc->before_step >= 0 && c.system.step < rc->before_step));
  });
  for (const auto& rej : latest.rejected) {
    ctx.sink->log_event(store::Level::warn,
                        "checkpoint " + rej.path.string() + " is damaged (" + rej.reason + "); falling back to an older one",
                        job.id);
    for (const auto& e : set.list())
      if (e.path == rej.path) ctx.sink->mark_checkpoint_bad(job.id, e.step);
  }
  // A branch of a shared trajectory with no checkpoint of its own starts from
  // the state its trunk left for it, or from one it kept (trunk.hpp).
  std::optional<Checkpoint> branch_start;
  if (!rc && !latest.found()) branch_start = find_branch_start(ctx, job);
  double watched = 0.0;  // trunk: running max of |r - r0|/r0 over every force call
  auto restore = [&](Checkpoint& c) {
    s = std::move(c.system);
    integ.deformation = c.extra.deformation;
    phi_segment = int(extra_value(c.extra, "phi_segment", -1));
    next_strain_ckpt = extra_value(c.extra, "next_strain_checkpoint", next_strain_ckpt);
    finished = extra_value(c.extra, "finished", 0) != 0;
    last_phi = extra_value(c.extra, "phi", nan);
    watched = extra_value(c.extra, "watched_bond_strain", 0.0);
    // Before issue 25 the value was stored only while watching, which was exact.
    watch_exact = extra_value(c.extra, "watch_exact", c.extra.values.count("watched_bond_strain") ? 1 : 0) == 1;
    max_strain_hist = c.extra.max_bond_strain;
    written.clear();
    for (const auto& [key, step] : c.extra.values)
      if (key.rfind("target_written:", 0) == 0) written[std::strtod(key.c_str() + 15, nullptr)] = std::int64_t(step);
    if (c.extra.values.count("phi_max")) {
      phi_max = c.extra.values.at("phi_max");
    } else {
      // Before issue 25: an index into the target list of that run (assumed unchanged).
      const auto k = std::min(targets.size(), std::size_t(extra_value(c.extra, "next_target", 0)));
      phi_max = k > 0 ? targets[k - 1] : -INFINITY;
      for (std::size_t t = 0; t < k; ++t) written.emplace(targets[t], -1);
    }
    next_target = std::size_t(std::upper_bound(targets.begin(), targets.end(), phi_max) - targets.begin());
  };
  // Targets behind the restored position that have no state: added to the
  // campaign after this compaction had passed them. Their measurements fail
  // and say so (run_measurement); they are never given another phi's state.
  auto report_passed = [&] {
    for (std::size_t t = 0; t < next_target; ++t)
      if (!written.count(targets[t]))
        ctx.sink->log_event(store::Level::warn,
                            "target phi " + std::to_string(targets[t]) +
                                " was added after this compaction had passed it (largest phi so far " +
                                std::to_string(phi_max) + "): it has no state there",
                            job.id);
  };
  if (latest.found()) {
    restore(*latest.checkpoint);
    if (rc) {
      ctx.sink->log_event(store::Level::info, "recomputing the state at target phi " + std::to_string(rc->target) +
                                                  " from the checkpoint at step " + std::to_string(s.step), job.id);
    } else {
      ctx.sink->rewind_job(job.id, s.step);
      ctx.sink->log_event(store::Level::info, "resumed from checkpoint at step " + std::to_string(s.step) +
                                                  (latest.rejected.empty() ? "" : " (fell back past a damaged one)"),
                          job.id);
      report_passed();
    }
  } else if (branch_start) {
    restore(*branch_start);
    ctx.sink->share_trunk_rows(job.trunk, job.id, s.step);
    // The targets the trunk wrote before the branch step: its files with this
    // job's model. One that cannot be read is left out (and reported): this
    // job's measurement of it recomputes it (run_measurement).
    std::vector<double> behind;
    for (std::size_t t = 0; t < next_target; ++t)
      if (written.count(targets[t])) behind.push_back(targets[t]);
    share_trunk_targets(ctx, job, behind);
    report_passed();
    ctx.sink->log_event(store::Level::info,
                        "branched off " + job.trunk + " at step " + std::to_string(s.step) + " (shared trajectory)",
                        job.id);
  } else {
    s = load_scene(ctx, job);
    s.effects = cj.effects;
    s.model = cj.model;
    s.contacts.skin = prot.skin;
    s.contacts.invalidate();
    s.forces_current = false;
    integ.deformation.reference = s.box;
    integ.deformation.t_reference = s.time;
    std::vector<RateSegment> segs;
    phi_segment = extend_schedule(prot, segs, 0, 0.0);
    integ.deformation.compaction = StrainSchedule(segs);
    if (!rc) ctx.sink->rewind_job(job.id, -1);
    else
      ctx.sink->log_event(store::Level::info,
                          "recomputing the state at target phi " + std::to_string(rc->target) + " from step 0", job.id);
  }

  // Trunk of shared trajectories: the branches not yet released and the
  // ladder strains ahead (a recomputation hands nothing off).
  Trunk trunk = rc ? Trunk() : Trunk(ctx, job, watched, watch_exact, s.step);
  s.watch_bond_strain = trunk.watching();
  s.watched_bond_strain = watched;
  watch_exact = watch_exact && s.watch_bond_strain;

  const std::size_t n = s.size();
  JobOutcome out;
  Progress progress(job.id, ctx.rank);
  auto last_ckpt = std::chrono::steady_clock::now();
  std::vector<store::TimeseriesRow> rows;

  auto flush = [&] {
    if (!rc) ctx.sink->append_timeseries(job.id, rows);
    rows.clear();
  };
  auto extra_now = [&] {
    CheckpointExtra x;
    x.job_params = job.canonical;
    x.deformation = integ.deformation;
    x.rng_state = "none: phi samples are seeded from (job, step)";
    x.max_bond_strain = max_strain_hist;
    x.values["phi_segment"] = phi_segment;
    x.values["next_strain_checkpoint"] = next_strain_ckpt;
    x.values["finished"] = finished ? 1 : 0;
    x.values["phi"] = last_phi;
    // Always (issue 25): the watched maximum, and whether it is exact.
    x.values["watched_bond_strain"] = s.watched_bond_strain;
    x.values["watch_exact"] = watch_exact ? 1 : 0;
    // The targets by value: the largest phi so far, the one ahead, the ones written.
    x.values["phi_max"] = phi_max;
    x.values["heading_target"] = next_target < targets.size() ? targets[next_target] : INFINITY;
    for (const auto& [t, step] : written) x.values[target_key(t)] = double(step);
    return x;
  };

  // Releases the branches and keeps the ladder states the watch has passed
  // (all, at the end: trunk.hpp); the watch ends with the last of them.
  auto release = [&](bool at_end) {
    if (!trunk.watching()) return;
    // the trunk's rows up to here are in the database before a branch copies them
    if (trunk.has_pending()) flush();
    trunk.release(s, at_end, extra_now);
    if (!trunk.watching()) {
      s.watch_bond_strain = false;
      watch_exact = false;
    }
  };
  auto hold = [&] { trunk.hold(s, extra_now()); };
  auto checkpoint_now = [&] {
    if (rc) return;  // a recomputation stores nothing but its target
    release(false);
    hold();
    flush();
    const CheckpointExtra x = extra_now();
    if (kill.checkpoint > 0 && ++checkpoints_written == kill.checkpoint) {
      // Test hook: a kill half-way through the write.
      const fs::path tmp = set.path_for(s.step).string() + ".tmp";
      checkpoint::write_checkpoint(tmp, s, x);
      fs::resize_file(tmp, fs::file_size(tmp) / 2);
      std::raise(SIGKILL);
    }
    const fs::path p = set.write(s, x);
    store::CheckpointRow row;
    row.job_id = job.id;
    row.step = s.step;
    row.time = s.time;
    row.strain = integ.deformation.strain_at(s.time);
    row.max_strain = max_strain_hist;
    row.path = fs::absolute(p).string();
    ctx.sink->insert_checkpoint(row);
    set.prune(std::size_t(std::max(1, spec.checkpoint.keep)));
    last_ckpt = std::chrono::steady_clock::now();
  };

  // One row: thermo and phi of the current state; judges targets, segment ends, stop.
  auto take_row = [&](const ForceTally& tally) {
    const Thermo th = measure_thermo(s, tally);
    if (!finite(th)) throw std::runtime_error("the state became non-finite at step " + std::to_string(s.step) +
                                              " (timestep too large or rate too fast?)");
    PhiOptions po;
    po.points = tracking_points;
    po.seed = tracking_seed(job.trajectory.empty() ? job.id : job.trajectory, s.step);
    const double phi = measure_phi(s, po).phi;
    last_phi = phi;
    const double strain = integ.deformation.strain_at(s.time);
    max_strain_hist = std::max(max_strain_hist, th.max_strain);
    phi_max = std::max(phi_max, phi);
    rows.push_back(make_row(th, strain, phi));
    if (phi_segment >= 0 && phi >= prot.schedule[std::size_t(phi_segment)].until_phi) {
      std::vector<RateSegment> segs = integ.deformation.compaction.segments();
      segs.back().until_strain = strain;
      phi_segment = extend_schedule(prot, segs, std::size_t(phi_segment) + 1, strain);
      integ.deformation.compaction = StrainSchedule(segs);
    }
    while (next_target < targets.size() && phi >= targets[next_target]) {
      const double t = targets[next_target];
      written[t] = s.step;
      ++next_target;
      if (rc) {
        if (t != rc->target) continue;
        write_replacing(ctx, rc->out, s, extra_now());
        rc->written = true;
        finished = true;
      } else {
        flush();
        const fs::path tp = target_path(ctx.workdir, job.id, t);
        fs::create_directories(tp.parent_path());
        checkpoint::write_checkpoint(tp, s, extra_now());
      }
    }
    const campaign::StopSpec& st = prot.stop;
    if ((st.has_phi() && phi >= st.phi) || (st.has_pressure() && th.pressure / e_eff() >= st.pressure) ||
        (st.has_volumetric_strain() && 3.0 * strain >= st.volumetric_strain))
      finished = true;
    progress.update(s.step, phi, th.pressure / e_eff(), integ.deformation.compaction.rate_at(s.time - integ.deformation.t_reference),
                    prot.dt, next_target < targets.size() ? targets[next_target] : nan);
  };

  if (branch_start) {
    checkpoint_now();  // the branch's own first checkpoint: later resumes start here
  } else if (!latest.found()) {
    integ.setup(s);
    take_row(compute_forces(s, true));  // same forces again (deterministic), with the tally
    if (!finished) checkpoint_now();    // step 0: a resume never rebuilds the start
  }
  release(false);
  hold();
  const std::int64_t every = std::max<std::int64_t>(1, prot.thermo_every);
  const ExplosionGuard guard(s);
  // Steps run in stretches that end where something looks at the state: a
  // row, the kill hook's step, the step whose strain reaches the next strain
  // checkpoint, and at most max_stretch steps (so a stop signal or a
  // checkpoint due by the clock waits no longer than that). Within a stretch
  // Integrator::run joins each step's end to the next one's start, with the
  // bits of stepping one at a time and the guard judging every step.
  const std::int64_t max_stretch = std::clamp<std::int64_t>(std::int64_t(5e7 / double(std::max<std::size_t>(n, 1))), 4, 64);
  integ.setup(s);  // the clock's origin, which the strain of the steps ahead is computed from
  auto strain_after = [&](std::int64_t step) {
    return integ.deformation.strain_at(s.time_origin + double(step - s.step_origin) * integ.dt);
  };
  while (!finished) {
    std::int64_t k = std::min(every - s.step % every, max_stretch);
    if (kill.step > s.step && (kill.job.empty() || kill.job == job.id)) k = std::min(k, kill.step - s.step);
    for (std::int64_t j = 1; j < k; ++j)
      if (strain_after(s.step + j) >= next_strain_ckpt) { k = j; break; }
    const bool want = (s.step + k) % every == 0;
    // throws InstabilityError at the step the guard objects to, before it reaches a row or a checkpoint
    const ForceTally tally = integ.run(s, k, &guard);
    out.particle_steps += std::int64_t(n) * k;
    if (want) {
      take_row(tally);
      release(false);
      hold();
    }
    if (kill.step >= 0 && s.step == kill.step && (kill.job.empty() || kill.job == job.id)) {
      flush();
      std::raise(SIGKILL);
    }
    bool due = *ctx.stop != 0 || finished;
    const double strain = integ.deformation.strain_at(s.time);
    if (strain >= next_strain_ckpt) {
      while (next_strain_ckpt <= strain) next_strain_ckpt += spec.checkpoint.every_strain;
      due = true;
    }
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - last_ckpt).count() >=
        spec.checkpoint.every_seconds)
      due = true;
    if (due) checkpoint_now();
    if (*ctx.stop != 0 && !finished) {
      progress.finish("interrupted at step " + std::to_string(s.step) +
                      (rc ? " (recomputing a target state: the next run starts it again)" : ", checkpoint written"));
      out.status = store::JobStatus::interrupted;
      return out;
    }
  }
  release(true);
  flush();
  if (!rc && next_target < targets.size())
    ctx.sink->log_event(store::Level::warn,
                        "stopped before reaching target phi " + std::to_string(targets[next_target]), job.id);
  progress.finish("done at step " + std::to_string(s.step) + ", phi " + std::to_string(last_phi));
  return out;
}

JobOutcome run_job(const JobContext& ctx, const PlannedJob& job) {
  try {
    switch (job.kind) {
      case store::JobKind::build: return run_build(ctx, job);
      case store::JobKind::compact: return run_compaction(ctx, job);
      case store::JobKind::measure: return run_measurement(ctx, job);
    }
  } catch (const std::exception& e) {
    JobOutcome o;
    o.status = store::JobStatus::failed;
    o.error = e.what();
    return o;
  }
  return {};
}

}  // namespace gp::run
