// The planner (decisions at the top of plan.hpp).
#include "campaign/plan/plan.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>
#include <tuple>

#include "campaign/store/params_json.hpp"

namespace gp::campaign {

std::uint64_t fnv1a64(const std::string& s) {
  std::uint64_t h = 14695981039346656037ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string job_id_of(const std::string& canonical) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a64(canonical)));
  return buf;
}

const PlannedJob* Plan::find(const std::string& id) const {
  for (const PlannedJob& j : jobs)
    if (j.id == id) return &j;
  return nullptr;
}

std::vector<const PlannedJob*> Plan::children(const std::string& id) const {
  std::vector<const PlannedJob*> out;
  for (const PlannedJob& j : jobs)
    if (j.parent == id) out.push_back(&j);
  return out;
}

namespace {

constexpr double pi = 3.14159265358979323846;
constexpr double number_density = 1.23;  // particles per d^3 of the solid (DESIGN.md)

// Atom count from a LAMMPS data file's header ("N atoms"); 0 if not found.
double data_file_atoms(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  for (int k = 0; k < 50 && std::getline(in, line); ++k) {
    long long n = 0;
    char word[16] = {};
    if (std::sscanf(line.c_str(), "%lld %15s", &n, word) == 2 && std::string(word) == "atoms") return double(n);
  }
  return 0;
}

// phi of a freshly built scene. A bulk solid: the amorphous solid's 0.644.
// Grains: the builder packs spheres of radius ~R + d/2 to the verge of
// jamming (random close packing, 0.64) and phi counts each grain's hull,
// about (R / (R + d/2))^3 of that sphere: measured 0.323, 0.410 and 0.435
// for R = 2, 3 and 4 d (campaigns/quickstart.yaml, paper-small.yaml; this
// law gives 0.328, 0.403, 0.449).
double initial_phi(const SceneSpec& s) {
  if (s.kind != SceneKind::grains) return 0.644;
  const double R = s.grains.radius;
  return 0.64 * std::pow(R / (R + 0.5), 3);
}

// Per-edge strain at which phi0 exp(3 eps) reaches phi.
double strain_to_phi(double phi0, double phi) { return phi > phi0 ? std::log(phi / phi0) / 3.0 : 0.0; }

std::string num(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  return buf;
}

std::string human(double x) {
  char buf[40];
  if (x >= 1e12) std::snprintf(buf, sizeof buf, "%.2fT", x / 1e12);
  else if (x >= 1e9) std::snprintf(buf, sizeof buf, "%.2fG", x / 1e9);
  else if (x >= 1e6) std::snprintf(buf, sizeof buf, "%.2fM", x / 1e6);
  else if (x >= 1e3) std::snprintf(buf, sizeof buf, "%.1fk", x / 1e3);
  else std::snprintf(buf, sizeof buf, "%.0f", x);
  return buf;
}

std::string duration(double s) {
  char buf[40];
  if (s < 120) std::snprintf(buf, sizeof buf, "%.1f s", s);
  else if (s < 7200) std::snprintf(buf, sizeof buf, "%.1f min", s / 60);
  else if (s < 2 * 86400) std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  else std::snprintf(buf, sizeof buf, "%.1f d", s / 86400);
  return buf;
}

}  // namespace

double estimate_particles(const SceneSpec& scene) {
  switch (scene.kind) {
    case SceneKind::grains:
      return double(scene.grains.count) *
             std::round(number_density * 4.0 / 3.0 * pi * std::pow(scene.grains.radius, 3));
    case SceneKind::bulk: return std::round(number_density * std::pow(scene.bulk.side, 3));
    case SceneKind::from_data: return data_file_atoms(scene.from_data.path);
  }
  return 0;
}

std::pair<double, double> estimate_compaction(const SceneSpec& scene, const ProtocolSpec& p) {
  const double phi0 = initial_phi(scene);
  double stop = std::numeric_limits<double>::infinity();
  if (p.stop.has_phi()) stop = std::min(stop, strain_to_phi(phi0, p.stop.phi));
  if (p.stop.has_volumetric_strain()) stop = std::min(stop, p.stop.volumetric_strain / 3.0);
  if (p.stop.has_pressure() && !std::isfinite(stop)) stop = strain_to_phi(phi0, 0.95);
  double eps = 0, steps = 0;
  for (const RateStep& r : p.schedule) {
    double end = stop;
    if (r.has_until_strain()) end = std::min(end, r.until_strain);
    if (r.has_until_phi()) end = std::min(end, strain_to_phi(phi0, r.until_phi));
    if (r.has_for_strain()) end = std::min(end, r.end_strain(eps));  // from where the previous segments end
    // An adaptive segment's rate is known only when it runs: the estimate
    // takes the geometric mean of its bounds, the middle of the range it
    // moves in on a log scale (a run reports what it took: jobs.particle_steps).
    const double rate = r.adaptive ? std::sqrt(r.adaptive->rate_min * r.adaptive->rate_max) : r.rate;
    if (end > eps && rate > 0) {
      steps += (end - eps) / (rate * p.dt);
      eps = end;
    }
    if (eps >= stop) break;
  }
  return {eps, std::ceil(steps)};
}

double estimate_branch_strain(const SceneSpec& scene, double eps_p) {
  // Measured in the elastic limit (eps_p = 1.0) of campaigns/quickstart.yaml
  // (R = 3 d), paper-small.yaml (R = 4 d) and an R = 2 d test scene: the
  // largest bond strain of a packing of grains is 0.01 near phi = 0.53 and
  // grows about tenfold per 0.11 of phi, for R = 2 to 4 d and rates 2e-4 to
  // 1e-5. A bulk solid is loaded from the start: max|e| ~ 2.1 eps (the
  // tests' 6 d cube at 2e-4).
  // Grains larger than 4 d start closer to jamming (initial_phi); there the
  // 0.01 point is put 0.02 above the start, a guess no run has checked yet.
  if (scene.kind != SceneKind::grains) return eps_p / 2.1;
  const double phi0 = initial_phi(scene);
  const double phi = std::max(0.53, phi0 + 0.02) + 0.11 * std::log10(eps_p / 0.01);
  return strain_to_phi(phi0, std::max(phi, phi0));
}

std::string target_file_name(const std::string& compact_id, double target_phi) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s.phi%.6g.h5", compact_id.c_str(), target_phi);
  return buf;
}

Plan make_plan(const CampaignSpec& c) {
  Plan plan;
  std::vector<PlannedJob> builds, compacts, measures;
  std::map<std::string, bool> seen;
  const double speed = default_ns_per_particle_step * 1e-9;
  for (std::size_t v = 0; v < c.variants.size(); ++v) {
    const Variant& var = c.variants[v];
    const double n = estimate_particles(var.scene);
    for (std::uint64_t seed : c.seeds) {
      PlannedJob b;
      b.kind = store::JobKind::build;
      b.canonical = canonical(var.scene, var.scene.kind == SceneKind::from_data ? 0 : seed);
      b.id = job_id_of(b.canonical);
      b.variant = v;
      b.seed = seed;
      b.particles = n;
      b.memory_bytes = n * bytes_per_particle;
      // Builders quench with FIRE: a few thousand force calls of contacts only (~1/3 the full model).
      b.steps = 5000;
      b.particle_steps = n * b.steps / 3;
      b.wall_seconds = b.particle_steps * speed;
      if (!seen[b.id]) {
        seen[b.id] = true;
        builds.push_back(b);
      }
      const bool share = c.share_trajectories && var.effects.bonds && var.effects.plasticity && c.eps_p.size() > 1;
      double trunk_eps = -INFINITY;
      for (double e : c.eps_p) trunk_eps = std::max(trunk_eps, e);
      std::string trunk_id;
      const std::size_t group_begin = compacts.size();
      for (double eps_p : c.eps_p) {
        const CompactionJob cj = compaction_job(c, v, seed, eps_p);
        CompactionJob shared = cj;
        shared.model.eps_p = 0.0;
        PlannedJob j;
        j.kind = store::JobKind::compact;
        j.canonical = canonical(cj);
        j.id = job_id_of(j.canonical);
        j.parent = b.id;
        j.variant = v;
        j.seed = seed;
        j.eps_p = eps_p;
        j.trajectory = job_id_of("trajectory|" + canonical(shared));
        j.particles = n;
        j.memory_bytes = n * bytes_per_particle;
        std::tie(j.strain, j.steps) = estimate_compaction(var.scene, var.protocol);
        j.particle_steps = n * j.steps;
        j.wall_seconds = j.particle_steps * speed;
        j.targets = var.measure.targets;
        PlannedJob* owner = nullptr;  // the compaction these measurements read
        bool secondary = false;
        if (seen[j.id]) {
          // The same compaction from another variant (one differing only in
          // what it measures): measured here too, at the union of targets.
          for (PlannedJob& o : compacts)
            if (o.id == j.id) owner = &o;
          std::vector<double>& t = owner->targets;
          t.insert(t.end(), var.measure.targets.begin(), var.measure.targets.end());
          std::sort(t.begin(), t.end());
          t.erase(std::unique(t.begin(), t.end()), t.end());
          secondary = owner->variant != v;
        } else {
          seen[j.id] = true;
          if (share && eps_p == trunk_eps) trunk_id = j.id;
          compacts.push_back(j);
          owner = &compacts.back();
        }
        for (std::size_t t = 0; t < var.measure.targets.size(); ++t) {
          const double target = var.measure.targets[t];
          PlannedJob m;
          m.kind = store::JobKind::measure;
          m.canonical = j.id + "|" + canonical(var.measure, target);
          m.id = job_id_of(m.canonical);
          if (seen[m.id]) continue;
          seen[m.id] = true;
          m.parent = j.id;
          m.variant = v;
          m.seed = seed;
          m.eps_p = eps_p;
          m.target_phi = target;
          m.target_index = t;
          m.rows_by_measurement = secondary;
          m.particles = n;
          m.memory_bytes = n * bytes_per_particle;
          const double dt = var.protocol.dt;
          m.steps = var.measure.moduli ? (var.measure.bulk_strain + var.measure.shear_strain) / 1e-5 / dt : 0;
          // phi: ~50 ns per point and particle-independent; counted as particle-steps at the default
          // figure's speed (a measured cost, cost.hpp, then scales it too: a second-order error, as
          // phi of 1e7 points is ~0.5 s against the moduli's steps)
          m.particle_steps = n * m.steps + double(var.measure.phi_points) * 50e-9 / speed;
          m.wall_seconds = m.particle_steps * speed;
          measures.push_back(m);
        }
      }
      if (share && !trunk_id.empty()) {
        // The trunk first, then its branches with the steps they share.
        auto first = compacts.begin() + std::ptrdiff_t(group_begin);
        std::stable_partition(first, compacts.end(), [&](const PlannedJob& j) { return j.id == trunk_id; });
        PlannedJob& trunk = *first;
        std::vector<std::pair<double, std::string>> order;
        for (auto it = first + 1; it != compacts.end(); ++it) {
          PlannedJob& b = *it;
          b.trunk = trunk_id;
          ProtocolSpec upto = var.protocol;
          upto.stop = StopSpec{};
          upto.stop.volumetric_strain = 3.0 * std::min(estimate_branch_strain(var.scene, b.eps_p), b.strain);
          b.shared_steps = estimate_compaction(var.scene, upto).second;
          b.particle_steps = n * (b.steps - b.shared_steps);
          b.wall_seconds = b.particle_steps * speed;
          order.emplace_back(b.eps_p, b.id);
        }
        std::sort(order.begin(), order.end());
        for (const auto& [e, id] : order) trunk.branches.push_back(id);
      }
    }
  }
  // Builds, then each compaction followed by its measurements, so that a
  // serial run measures a finished compaction before it starts the next.
  for (PlannedJob& j : builds) plan.jobs.push_back(std::move(j));
  for (PlannedJob& c : compacts) {
    const std::string id = c.id;
    plan.jobs.push_back(std::move(c));
    for (PlannedJob& m : measures)
      if (m.parent == id) plan.jobs.push_back(std::move(m));
  }
  return plan;
}

std::string params_json(const PlannedJob& j) {
  std::string s = store::canonical_json(j.canonical);
  if (j.kind == store::JobKind::measure) s = store::json_with(std::move(s), "target_phi", num(j.target_phi));
  return store::json_with(std::move(s), "variant", std::to_string(j.variant));
}

store::JobRow job_row(const PlannedJob& j, std::int64_t campaign_id) {
  store::JobRow r;
  r.id = j.id;
  r.campaign_id = campaign_id;
  r.kind = j.kind;
  if (!j.parent.empty()) r.parent_id = j.parent;
  r.params = params_json(j);
  r.canonical = j.canonical;
  if (j.kind != store::JobKind::build) r.eps_p = j.eps_p;
  r.seed = std::int64_t(j.seed);
  r.status = j.trunk.empty() ? store::JobStatus::pending : store::JobStatus::waiting;
  return r;
}

void print_plan(const CampaignSpec& c, const Plan& plan, std::ostream& out) {
  std::size_t nb = 0, nc = 0, nm = 0, branches = 0;
  double ps = 0, wall = 0, mem = 0, saved = 0;
  for (const PlannedJob& j : plan.jobs) {
    (j.kind == store::JobKind::build ? nb : j.kind == store::JobKind::compact ? nc : nm)++;
    ps += j.particle_steps;
    wall += j.wall_seconds;
    mem = std::max(mem, j.memory_bytes);
    if (!j.trunk.empty()) {
      ++branches;
      saved += j.particles * j.shared_steps;
    }
  }
  char line[512];
  out << "campaign " << c.name << " (" << c.file << "): " << nb << " build, " << nc << " compaction, " << nm
      << " measurement jobs\n";
  if (!c.share_trajectories) out << "share_trajectories: off: every compaction runs from step 0\n";
  else if (branches == 0) out << "share_trajectories: on, but no group of compactions differs only in eps_p\n";
  else {
    std::snprintf(line, sizeof line,
                  "share_trajectories: on: %zu compaction(s) branch off the largest eps_p of their group "
                  "where their own eps_p is first reached, saving ~%s particle-steps (%.0f%% of the compactions)\n",
                  branches, human(saved).c_str(),
                  100 * saved /
                      std::max(
                          1.0, saved + [&] {
                            double cps = 0;
                            for (const PlannedJob& j : plan.jobs)
                              if (j.kind == store::JobKind::compact) cps += j.particle_steps;
                            return cps;
                          }()));
    out << line;
    for (const PlannedJob& j : plan.jobs) {
      if (j.branches.empty()) continue;
      std::snprintf(line, sizeof line, "  trunk %s (eps_p %.4g)\n", j.id.c_str(), j.eps_p);
      out << line;
      for (const std::string& b : j.branches) {
        const PlannedJob* bj = plan.find(b);
        std::snprintf(line, sizeof line, "    branch %s (eps_p %.4g): ~%s of %s steps shared\n", b.c_str(), bj->eps_p,
                      human(bj->shared_steps).c_str(), human(bj->steps).c_str());
        out << line;
      }
    }
  }
  std::snprintf(line, sizeof line, "%-16s %-8s %-16s %6s %8s %9s %10s %10s %9s %12s %10s\n", "id", "kind", "parent",
                "seed", "eps_p", "target", "particles", "memory", "strain", "part-steps", "wall");
  out << line;
  for (const PlannedJob& j : plan.jobs) {
    char eps[32] = "-", tgt[32] = "-", strain[32] = "-";
    if (j.kind != store::JobKind::build) std::snprintf(eps, sizeof eps, "%.4g", j.eps_p);
    if (j.kind == store::JobKind::measure) std::snprintf(tgt, sizeof tgt, "%.4g", j.target_phi);
    if (j.kind == store::JobKind::compact) std::snprintf(strain, sizeof strain, "%.4f", j.strain);
    std::snprintf(line, sizeof line, "%-16s %-8s %-16s %6llu %8s %9s %10.0f %10s %9s %12s %10s\n", j.id.c_str(),
                  std::string(store::to_string(j.kind)).c_str(), j.parent.empty() ? "-" : j.parent.c_str(),
                  static_cast<unsigned long long>(j.seed), eps, tgt, j.particles, (human(j.memory_bytes) + "B").c_str(),
                  strain, human(j.particle_steps).c_str(), duration(j.wall_seconds).c_str());
    out << line;
  }
  std::snprintf(line, sizeof line, "cost: %.0f ns per particle-step, %s\n", plan.cost.ns_per_particle_step,
                plan.cost.source.c_str());
  out << line;
  std::snprintf(line, sizeof line,
                "total: %s particle-steps, %s on one rank at %.0f ns/particle-step (the cost above); "
                "largest job needs ~%sB\n",
                human(ps).c_str(), duration(wall).c_str(), plan.cost.ns_per_particle_step, human(mem).c_str());
  out << line;
}

}  // namespace gp::campaign
