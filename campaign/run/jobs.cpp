// The jobs of a campaign. run_job hands each to its file: build_job.cpp,
// compaction.cpp (resume or start, the rows, checkpoints and target states,
// the stretches of steps) with trunk.cpp (a trunk's hand-off to its
// branches), measure_job.cpp. Their decisions are kept here together, as
// they depend on each other (the headers point here).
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
//    the same steps in any run. Phi near a threshold (issue 24): judged on the
//    tracked phi alone, the first row above a target is the first whose noise
//    (+-0.0035) put it there, so targets were met 0.004 early on average. When
//    the tracked phi of a row is within near_sigmas of its error below a phi
//    the row judges (the next target, a pending until_phi, the stop phi), the
//    row's phi is measured again with near_threshold_points points (seeded from
//    the same (job, step), another stream) and the thresholds are judged on
//    that phi (an info event gives it at each target and segment end); the row
//    keeps the tracked phi, so the rows are the same whatever the target list.
//    A crossing is then judged to within that error (~5e-4), and lands at most
//    one row's change of phi above the threshold. phi_max (which targets are
//    behind) is the largest phi judged. The exact volume relation (phi V
//    constant between rows) was not taken: phi here is the volume of the union
//    of the particles' spheres and the grains' hulls, and the overlaps of
//    bonded spheres grow as the grains are compressed, so phi V falls with
//    strain (on the tests' bulk cube phi goes from 0.650 to 0.700 where V falls
//    by 9%). A segment ending at until_phi is turned into an until_strain
//    segment at the strain of the row that crossed it, the for_strain segments
//    after it (up to the next until_phi) into until_strain segments ending at
//    that strain plus their lengths, and the schedule so resolved is part of
//    the checkpointed Deformation (a resume never resolves a segment again). An
//    adaptive segment (issue 24) is pending like an until_phi one: each row
//    sets the rate of the steps up to the next row from its pressure and
//    density (AdaptiveRate::next, a new schedule segment when the rate
//    changes), and ends it at its until_phi, or at the first row at or past its
//    end strain (until_strain, or for_strain from where it began:
//    "pending_end_strain" in the checkpoint values, absent before: none). The
//    rate so set is the schedule's last segment, so the checkpointed
//    Deformation is all the state it needs.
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

#include <exception>

#include "campaign/run/build_job.hpp"
#include "campaign/run/compaction.hpp"
#include "campaign/run/measure_job.hpp"

namespace gp::run {

namespace fs = std::filesystem;
using campaign::PlannedJob;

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
