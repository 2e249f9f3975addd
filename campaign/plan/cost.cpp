// The cost of a particle-step (decisions at the top of cost.hpp).
#include "campaign/plan/cost.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include "campaign/run/jobs.hpp"
#include "core/backend/backend.hpp"
#include "core/build/bulk_solid.hpp"
#include "core/build/replicate.hpp"
#include "core/integrate/explosion_guard.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/measure/packing_fraction.hpp"
#include "core/measure/thermo.hpp"

namespace gp::campaign {

namespace {
using clk = std::chrono::steady_clock;
double seconds_since(clk::time_point t0) { return std::chrono::duration<double>(clk::now() - t0).count(); }

std::string with_commas(double x) {
  const std::string d = std::to_string(static_cast<long long>(std::llround(x)));
  std::string s;
  for (std::size_t k = 0; k < d.size(); ++k) {
    if (k > 0 && (d.size() - k) % 3 == 0) s += ',';
    s += d[k];
  }
  return s;
}
}  // namespace

Cost default_cost() { return Cost{}; }

std::optional<Cost> cost_from_db(store::Store& db, const std::string& campaign, const std::string& db_path) {
  const std::optional<std::int64_t> id = db.campaign_id(campaign);
  if (!id) return std::nullopt;
  const store::Store::WorkDone w = db.finished_compactions(*id);
  if (w.jobs == 0 || !(w.particle_steps > 0) || !(w.wall_seconds > 0)) return std::nullopt;
  Cost c;
  c.ns_per_particle_step = 1e9 * w.wall_seconds / w.particle_steps;
  c.source = "from " + std::to_string(w.jobs) + " finished job" + (w.jobs == 1 ? "" : "s") + " in DB (" + db_path + ")";
  return c;
}

Cost probe_cost(const CampaignSpec& c, const Plan& plan, const ProbeOptions& o) {
  if (c.variants.empty()) throw std::invalid_argument("probe_cost: the campaign has no variant");
  // The variant whose compactions cost the most, and its most expensive compaction.
  std::map<std::size_t, double> work;
  const PlannedJob* costliest = nullptr;
  for (const PlannedJob& j : plan.jobs) {
    if (j.kind != store::JobKind::compact) continue;
    work[j.variant] += j.particle_steps;
  }
  std::size_t v = 0;
  for (const auto& [k, w] : work)
    if (w > work[v]) v = k;
  for (const PlannedJob& j : plan.jobs)
    if (j.kind == store::JobKind::compact && j.variant == v &&
        (!costliest || j.particle_steps > costliest->particle_steps))
      costliest = &j;
  const Variant& var = c.variants[v];
  const std::uint64_t seed = c.seeds.empty() ? 1 : c.seeds.front();
  const double eps_p = costliest ? costliest->eps_p : (c.eps_p.empty() ? 1.0 : c.eps_p.front());
  const CompactionJob cj = compaction_job(c, v, seed, eps_p);
  const ProtocolSpec& prot = var.protocol;

  if (o.threads > 0) omp_set_num_threads(o.threads);
  const int threads = omp_get_max_threads();
  const auto t_start = clk::now();

  // The solid: the scene itself if it is a small enough bulk solid, else a
  // bulk solid of the scene's particle count, capped.
  const double n_scene = estimate_particles(var.scene);
  AmorphousOptions ao;
  ao.seed = seed;
  bool itself = false;
  if (var.scene.kind == SceneKind::bulk && n_scene <= double(o.max_particles)) {
    ao.side = var.scene.bulk.side;
    ao.number_density = var.scene.bulk.solid.phi_insert * 6.0 / 3.14159265358979323846;
    itself = true;
  }
  // Larger ones: a solid of about probe_base_particles built, repeated r^3
  // times to near the scene's count (building the whole takes minutes).
  const double n_want = std::clamp(n_scene, 300.0, double(o.max_particles));
  int r = 1;
  if (!itself) {
    r = std::max(1, int(std::lround(std::cbrt(n_want / probe_base_particles))));
    ao.side = std::cbrt(n_want / double(r * r * r) / ao.number_density);
  }
  System s = bulk_solid(ao);
  if (r > 1) s = replicated(s, r);
  s.sort_spatially();
  s.effects = cj.effects;
  s.model = cj.model;
  s.contacts.skin = prot.skin;
  s.contacts.invalidate();
  s.forces_current = false;
  Integrator integ;
  integ.dt = prot.dt;
  integ.deformation.reference = s.box;
  integ.deformation.t_reference = s.time;
  double rate = 1e-4;
  if (!prot.schedule.empty()) {
    const RateStep& first = prot.schedule.front();  // adaptive: as the plan's estimate takes it (plan.cpp)
    rate = first.adaptive ? std::sqrt(first.adaptive->rate_min * first.adaptive->rate_max) : first.rate;
  }
  integ.deformation.compaction = StrainSchedule::constant(rate);
  integ.setup(s);
  integ.run(s, 20);  // warm-up, untimed
  const ExplosionGuard guard(s);

  // Steps in the stretches a compaction runs (campaign/run/jobs.cpp).
  const std::size_t n = s.size();
  const std::int64_t every = std::max<std::int64_t>(1, prot.thermo_every);
  const std::int64_t stretch = std::min<std::int64_t>(
      every, std::clamp<std::int64_t>(std::int64_t(5e7 / double(std::max<std::size_t>(n, 1))), 4, 64));
  // In rounds of about probe_round_steps steps: the figure is the median
  // round's, so that a moment of another process's load does not decide it.
  std::int64_t steps = 0;
  std::vector<double> per_step;  // seconds per step of each round
  const auto t0 = clk::now();
  while (steps < o.steps && (steps == 0 || seconds_since(t0) < o.budget_seconds)) {
    const auto tr = clk::now();
    std::int64_t in_round = 0;
    while (in_round < probe_round_steps && steps < o.steps) {
      const std::int64_t k = std::min<std::int64_t>({stretch, o.steps - steps, probe_round_steps - in_round});
      integ.run(s, k, &guard, false);  // untallied, as a compaction's stretches that end at no row
      steps += k;
      in_round += k;
    }
    per_step.push_back(seconds_since(tr) / double(in_round));
  }
  std::sort(per_step.begin(), per_step.end());
  const std::size_t m = per_step.size();
  const double step_seconds_each = m % 2 ? per_step[m / 2] : 0.5 * (per_step[m / 2 - 1] + per_step[m / 2]);
  // One row, as a compaction takes it every thermo_every steps: its
  // stretch's tallied last force call (here the same forces again, tallied)
  // and the measurements.
  const auto t1 = clk::now();
  const Thermo th = measure_thermo(s, compute_forces(s, true));
  PhiOptions po;
  po.points = run::tracking_points;
  po.seed = seed;
  const double phi = measure_phi(s, po).phi;
  const double row_seconds = seconds_since(t1);
  if (!std::isfinite(th.pressure) || !std::isfinite(phi))
    throw std::runtime_error("the cost probe's state became non-finite (timestep too large or rate too fast?)");

  Cost cost;
  cost.ns_per_particle_step = 1e9 * (step_seconds_each + row_seconds / double(every)) / double(n);
  char buf[256];
  std::snprintf(
      buf, sizeof buf,
      "from a %.1f s probe of a %s-particle bulk solid%s, %d thread%s (%lld steps timed, median of %zu rounds)",
      seconds_since(t_start), with_commas(double(n)).c_str(), itself ? " (the scene)" : "", threads,
      threads == 1 ? "" : "s", static_cast<long long>(steps), m);
  cost.source = buf;
  return cost;
}

void apply_cost(Plan& plan, const Cost& cost) {
  plan.cost = cost;
  for (PlannedJob& j : plan.jobs) j.wall_seconds = j.particle_steps * cost.ns_per_particle_step * 1e-9;
}

}  // namespace gp::campaign
