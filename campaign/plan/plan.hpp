#pragma once
// The planner: a validated CampaignSpec expanded into a job graph with stable
// ids, and what each job will cost.
//
// Decisions (issue 4):
//  - Three kinds of job. build: one per distinct (scene, seed) over all
//    variants, saved as a checkpoint file <workdir>/scenes/<id>.h5 (exact
//    bits, r0 included; a LAMMPS data file would lose r0). compact: one per
//    variant x seed x eps_p, starts from its build job's scene. measure: one
//    per compaction x target phi, runs on the checkpoint the compaction writes
//    when it first passes the target (<workdir>/targets/<compact id>.phi<t>.h5).
//  - Job id = FNV-1a 64 of the canonical string, as 16 lower-case hex digits.
//    FNV-1a is byte-wise, so it is the same on every platform and compiler.
//    build: fnv(canonical(scene, seed)); compact: fnv(canonical(job));
//    measure: fnv(compact id + "|" + canonical(measure, target)). Adding an
//    eps_p, a seed or a target adds jobs and keeps every old id.
//  - share_trajectories (issue 7, default on): the compactions of one
//    (variant, seed) that differ only in eps_p form a group when the
//    effects include bonds and plasticity and the group has two or more
//    eps_p. Its largest eps_p is the trunk: it runs from step 0 and watches
//    the running maximum of |r - r0|/r0 on every force call. Every other job
//    of the group is a branch: it waits (status 'waiting') until the trunk
//    knows the last state whose running maximum is still <= the branch's
//    eps_p, then starts from that state (campaign/run/jobs.cpp). A job's
//    parent stays its build job (the scene it comes from); `trunk` and
//    `branches` say who shares with whom. The trunk comes first in the plan
//    so that a serial run computes it before its branches.
//  - Variants that differ only in what they measure share one compaction
//    (same canonical string). It writes target states at the union of their
//    targets, and each variant gets its own measurement jobs; the rows of a
//    variant other than the compaction's first are keyed by the measurement
//    job's id (measurements.job_id), since (compaction, target) is taken.
//  - Every compaction of a group draws its phi-tracking points from the
//    group's trajectory id (the canonical string without eps_p), so a
//    branch's rows before and after its branch point are the rows a run from
//    step 0 would write.
//  - Cost: particles from the scene (grains: count x 1.23 (4/3) pi R^3;
//    bulk: round(1.23 side^3); data file: its atom count). Steps of a
//    compaction from the rate schedule and the stop condition, assuming
//    phi = phi0 exp(3 eps) (eps = per-edge true strain) with phi0 =
//    0.64 (R / (R + d/2))^3 for a packing of grains (the builder's output,
//    see plan.cpp) and 0.644 for a bulk solid (the solid's density); a pressure-only stop is costed as phi = 0.95. That
//    law overestimates the strain once the packing is dense (phi saturates), so the estimate is an upper bound there.
//    Measurement: the moduli's two deformations (strain / rate 1e-5 / dt steps each) plus phi points.
//  - Wall time = particle-steps x the cost of a particle-step: the default
//    figure (below) from make_plan; `grainpress plan` measures it instead
//    (campaign/plan/cost.hpp: from the database's finished jobs, or a probe)
//    and prints where it came from.
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "campaign/spec/campaign_spec.hpp"
#include "campaign/store/store.hpp"

namespace gp::campaign {

// What a particle-step costs: ns per particle-step and where the figure
// comes from (measured: campaign/plan/cost.hpp). The default is the
// unmeasured figure `grainpress plan --no-probe` uses. Measured on this
// 2-core machine, shared with compilers (load average 4 to 5), 2026-12:
// the probe (cost.hpp) of campaigns/paper.yaml's solid (33,993 particles)
// 55 to 59 ns on one thread; campaigns/quickstart.yaml (1,112 particles,
// rows every 200 steps), one thread, 121 ns from its finished jobs and 112
// ns from the probe. Two threads there ran at 47 ns when the load was low
// and 160 to 560 ns (quickstart's jobs: 452 ns) when it was high: a thread
// of a team that waits for a descheduled partner at every barrier. bench_core's
// full model alone, idle machine, 2 threads: 40 to 50 ns. 100 ns sits
// between the one-thread figures. The figure before (283 ns) came from the
// quick start's jobs on 2 threads under a load average of ~12.
inline constexpr double default_ns_per_particle_step = 100.0;

struct Cost {
  double ns_per_particle_step = default_ns_per_particle_step;
  std::string source = "default figure, not measured";  // printed after "cost: N ns per particle-step, "
};

// Memory of the state, bytes per particle: positions, velocities, forces,
// images, ids (100 B), ~15 bond entries x 21 B (partner, r0, e_p, flag),
// ~25 contact candidates x 8 B and the contact reference (224 B); doubled for
// the copy a measurement or checkpoint holds.
inline constexpr double bytes_per_particle = 2 * 640.0;

std::uint64_t fnv1a64(const std::string& s);
std::string job_id_of(const std::string& canonical);  // 16 hex digits of fnv1a64

struct PlannedJob {
  std::string id;
  store::JobKind kind = store::JobKind::compact;
  std::string parent;     // build job of a compaction, compaction of a measurement; empty for builds
  std::string canonical;  // what the id hashes (for a measurement: parent id + "|" + its string)
  std::size_t variant = 0;
  std::uint64_t seed = 1;
  double eps_p = std::numeric_limits<double>::quiet_NaN();       // compact and measure
  double target_phi = std::numeric_limits<double>::quiet_NaN();  // measure only
  std::size_t target_index = 0;                                  // measure only
  std::string trajectory;                                        // compact: id of the canonical string without eps_p
  std::string trunk;                  // compact branch: the job it branches from (empty: from step 0)
  std::vector<std::string> branches;  // compact trunk: the jobs branching off it, eps_p ascending
  std::vector<double> targets;        // compact: phi targets it writes states at (union over the variants sharing it)
  bool rows_by_measurement = false;   // measure: its rows are keyed by its own id, not its compaction's
                                      // (a variant measuring another variant's compaction differently)
  // Estimates
  double particles = 0;
  double memory_bytes = 0;
  double strain = 0;  // compaction: per-edge true strain to the stop condition
  double steps = 0;
  double particle_steps = 0;
  double wall_seconds = 0;
  double shared_steps = 0;  // branch: steps taken from the trunk instead of computed (estimate)
};

struct Plan {
  std::vector<PlannedJob> jobs;  // dependency order: builds, then each compaction and its measurements
  const PlannedJob* find(const std::string& id) const;
  std::vector<const PlannedJob*> children(const std::string& id) const;
  Cost cost;  // what wall_seconds were computed with (apply_cost, cost.hpp, sets another)
};

Plan make_plan(const CampaignSpec& c);

// Estimated particles of a scene (data file: read its header).
double estimate_particles(const SceneSpec& scene);
// Per-edge true strain and steps to the stop condition (see top of file).
std::pair<double, double> estimate_compaction(const SceneSpec& scene, const ProtocolSpec& p);

// Per-edge strain at which the largest |bond strain| of a compaction first
// reaches eps_p (estimate for the plan; see plan.cpp for its source).
double estimate_branch_strain(const SceneSpec& scene, double eps_p);

// The JSON stored in jobs.params.
std::string params_json(const PlannedJob& j);
store::JobRow job_row(const PlannedJob& j, std::int64_t campaign_id);

// The table `grainpress plan` prints.
void print_plan(const CampaignSpec& c, const Plan& plan, std::ostream& out);

// Where a measurement's input is written by its compaction.
std::string target_file_name(const std::string& compact_id, double target_phi);

}  // namespace gp::campaign
