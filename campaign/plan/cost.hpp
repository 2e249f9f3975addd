#pragma once
// What a particle-step costs, for the plan's wall times (issue 23).
//
// Decisions:
//  - Three sources, best first; `grainpress plan` prints which one it used.
//    * The database (--db, default the run's: <workdir>/results.sqlite,
//      campaign/run/runner.hpp): sum(particle_steps) / sum(wall_seconds)
//      over this campaign's compaction jobs that are done (the jobs table
//      sums both over attempts, so a resumed job counts all its work). It is
//      what `grainpress run` did on this machine with these scenes, phi
//      tracking, thermo rows and checkpoints included. One figure for the
//      campaign, not one per scene size: the jobs table holds no particle
//      count, and a campaign's compactions are mostly of one scene.
//    * A probe on this machine (no database, or none of its compactions
//      done): the compaction of the variant with the most particle-steps,
//      at its costliest eps_p, on a bulk solid of its particle count capped
//      at probe_max_particles (a solid of ~probe_base_particles built and
//      repeated r^3 times: building 34,000 particles whole takes 3 min),
//      with the variant's effects, model, skin, dt and first rate and the
//      explosion guard on, in the stretches a compaction runs, for
//      probe_steps steps on the thread count the run would use (--threads,
//      else OpenMP's default), after 20 untimed warm-up steps (building and
//      start-up excluded). The steps are timed in rounds of
//      probe_round_steps and the median round counts. A row (thermo and phi
//      from run::tracking_points points) is timed once and charged per step
//      as 1/thermo_every of it. A bulk-solid scene of at most
//      probe_max_particles is probed as itself. Whole probe, measured here:
//      0.1 s for the tests' 270-particle cube, 0.3 to 0.9 s for the quick
//      start's size, 1.6 to 1.8 s for 34,000 particles on one thread and 3.5
//      to 6.5 s on two threads of a loaded machine (the timed part stops
//      after probe_budget_seconds).
//    * Why not the figure of an idle machine: the probe measures the
//      machine as it is. On this 2-core machine shared with compilers two
//      threads ran 3 to 10 times slower than one (each waits for a
//      descheduled partner at every barrier), and so did the runs' jobs; the
//      database's figure, from whole jobs, is the one to trust once there
//      is one.
//    * The default figure (plan.hpp, --no-probe), said to be unmeasured.
//  - Grain packings are probed as bulk solids: the same bonds per particle
//    inside a grain, fewer at its surface, and the contacts of a compaction;
//    the quick start's grains (1,112 particles, one thread) cost 121 ns
//    per particle-step in its finished jobs, a probe of its size 112 ns:
//    less apart than the machine's load moves either.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "campaign/plan/plan.hpp"
#include "campaign/store/store.hpp"

namespace gp::campaign {

inline constexpr std::size_t probe_max_particles = 34000;  // a solid beyond the caches (~43 MB of state)
inline constexpr double probe_base_particles = 1300;       // built in ~0.2 s, then repeated (cost.cpp)
inline constexpr int probe_steps = 300;
inline constexpr std::int64_t probe_round_steps = 50;  // steps per timed round (the median round counts)
inline constexpr double probe_budget_seconds = 3.0;

Cost default_cost();

// From the finished compactions of the campaign named `campaign` in the
// store; nullopt if it has none (or no such campaign).
std::optional<Cost> cost_from_db(store::Store& db, const std::string& campaign, const std::string& db_path);

struct ProbeOptions {
  int threads = 0;  // 0: OpenMP's default
  int steps = probe_steps;
  double budget_seconds = probe_budget_seconds;
  std::size_t max_particles = probe_max_particles;
};
// Times the campaign's compaction on this machine (see top of file).
Cost probe_cost(const CampaignSpec& c, const Plan& plan, const ProbeOptions& o = {});

// Sets every job's wall_seconds from its particle-steps and the cost, and plan.cost.
void apply_cost(Plan& plan, const Cost& cost);

}  // namespace gp::campaign
