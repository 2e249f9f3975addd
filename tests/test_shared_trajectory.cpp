// Shared trajectories (issue 7), the core side: the watched bond strain
// decides exactly when a run with a smaller eps_p leaves the shared path.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "core/backend/backend.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/system/system.hpp"
#include "tests/scenes.hpp"

using namespace gp;
using namespace gp::test;

namespace {

// A jiggled FCC solid (about 500 particles) compacted fast enough that bond
// strains reach a few per cent within 600 steps.
System compacting_solid() {
  System s = jiggled_fcc(5, 1.0, 0.1, 1.5, 17);
  s.model.eps_p = 1.0;
  s.sort_spatially();
  return s;
}

Integrator compaction_of(const System& s) {
  Integrator integ;
  integ.deformation.reference = s.box;
  integ.deformation.compaction = StrainSchedule::constant(1e-4);  // per tau; 0.006 strain in 600 steps
  return integ;
}

// The largest |r - r0|/r0 of a state, by an independent minimum-image pass.
double largest_strain(const System& s) {
  double mx = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t k = s.bonds.row_begin(i); k < s.bonds.row_end(i); ++k) {
      const double r = norm(s.box.minimum_image(s.particles.x[s.bonds.partner[k]] - s.particles.x[i]));
      mx = std::max(mx, std::abs(r - s.bonds.r0[k]) / s.bonds.r0[k]);
    }
  return mx;
}

}  // namespace

TEST_CASE("The watched bond strain is the running maximum of |r - r0|/r0 over every force call", "[shared]") {
  System s = compacting_solid();
  s.watch_bond_strain = true;
  s.effects.contacts = false;  // bonds only: no contact list to keep
  double running = 0;
  for (int k = 0; k < 40; ++k) {
    jiggle(s, 0.01, 100 + std::uint64_t(k));  // a new state with strains up to ~1%
    compute_forces(s, k % 2 == 0);            // with and without the tally
    running = std::max(running, largest_strain(s));
    // Independent pass vs the force pass: the same r up to a few ulps of the
    // minimum image and sqrt, so a relative 1e-12 on strains of ~1e-2.
    REQUIRE(s.watched_bond_strain == Approx(running).epsilon(1e-12));
  }
  CHECK(running > 1e-3);
  System off = compacting_solid();  // not watched: stays zero
  off.effects.contacts = false;
  jiggle(off, 0.01, 7);
  compute_forces(off, true);
  CHECK(off.watched_bond_strain == 0.0);
}

TEST_CASE("A run whose eps_p stays above the watched strain is the watching run bit for bit - one just below it yields",
          "[shared]") {
  // The watching run: eps_p = 1.0 (never reached), strain watched.
  System w = compacting_solid();
  w.watch_bond_strain = true;
  Integrator wi = compaction_of(w);
  wi.setup(w);
  std::vector<double> watched{w.watched_bond_strain};
  std::vector<std::vector<Vec3>> x{w.particles.x};
  for (int k = 0; k < 600; ++k) {
    wi.step(w, false);
    watched.push_back(w.watched_bond_strain);
    x.push_back(w.particles.x);
  }
  const double m = watched.back();
  REQUIRE(m > 0);
  REQUIRE(w.bonds.count_activated() == 0);

  // eps_p exactly at the final watched maximum: no bond may yield (the rule
  // is strict), so every step has the same bits.
  System a = compacting_solid();
  a.model.eps_p = m;
  Integrator ai = compaction_of(a);
  ai.setup(a);
  REQUIRE(a.particles.x == x[0]);
  for (int k = 1; k <= 600; ++k) {
    ai.step(a, false);
    REQUIRE(a.particles.x == x[std::size_t(k)]);
  }
  CHECK(a.bonds.count_activated() == 0);
  CHECK(a.particles.v == w.particles.v);

  // eps_p one ulp below: the same bits until the step whose force call
  // first exceeds it, then at least one bond yields there.
  const double eps = std::nextafter(m, 0.0);
  std::size_t first = 0;
  while (watched[first] <= eps) ++first;
  System b = compacting_solid();
  b.model.eps_p = eps;
  Integrator bi = compaction_of(b);
  bi.setup(b);
  for (std::size_t k = 1; k < first; ++k) {
    bi.step(b, false);
    REQUIRE(b.particles.x == x[k]);
    REQUIRE(b.bonds.count_activated() == 0);
  }
  if (first > 0) bi.step(b, false);  // the force call of step `first` exceeds eps
  CHECK(b.bonds.count_activated() > 0);
}

// ---------------------------------------------------------------------------
// The campaign side: branched jobs end as jobs run from step 0.

#include <cstdio>
#include <random>

#include "campaign_fixture.hpp"

namespace {

using namespace gp_test;

// 8 grains of radius 2 d (~320 particles), eps_p in {1.0, 0.1, 0.02},
// compacted at 2e-4 per tau to phi 0.85 (~17,000 steps, a few seconds): 0.1
// and 0.02 first yield mid-way, so both branch off the elastic trunk.
std::string grain_campaign(bool share, const std::string& eps_p = "[1.0, 0.1, 0.02]") {
  return std::string("name: branchy\n") + (share ? "" : "share_trajectories: false\n") +
         "scene:\n  grains:\n    count: 8\n    radius: 2.0\n"
         "effects: [bonds, plasticity, contacts, contact_cubic, damping]\n"
         "sweep:\n  eps_p: " +
         eps_p +
         "\n  seeds: [1]\n"
         "protocol:\n  dt: 0.1\n  schedule:\n    - {rate: 2.0e-4}\n  stop:\n    phi: 0.85\n  thermo_every: 100\n"
         "measure:\n  targets: [0.6, 0.75]\n  phi:\n    points: 20000\n  moduli: {}\n  strains:\n    bins: 20\n"
         "checkpoint:\n  every_seconds: 900\n  every_strain: 0.01\n  keep: 3\n";
}

struct Ran {
  fs::path work, db;
};

Ran run_campaign(const fs::path& dir, const std::string& name, bool share, const std::string& env = "",
                 const std::string& eps_p = "[1.0, 0.1, 0.02]", const std::string& file_name = "") {
  const fs::path file =
      write_campaign(dir, grain_campaign(share, eps_p), (file_name.empty() ? name : file_name) + ".yaml");
  Ran r{dir / name, dir / name / "results.sqlite"};
  const int rc = grainpress("run " + file.string() + " --workdir " + r.work.string() + " --threads 1", env);
  if (env.empty()) REQUIRE(rc == 0);
  return r;
}

std::string output_of(const std::string& args) {
  std::string out;
  FILE* p = popen((std::string(GP_BINARY) + " " + args + " 2>&1").c_str(), "r");
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  pclose(p);
  return out;
}

std::string trunk_of(const fs::path& db) {
  gp::store::Store s = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
  return s.query("SELECT id FROM jobs WHERE kind = 'compact' AND eps_p = 1.0").rows.at(0).at(0).value;
}

void require_same_as_unbranched(const Ran& branched, const Ran& reference) {
  std::string why;
  REQUIRE(same_final_states(branched.work, reference.work, &why));
  INFO(why);
  REQUIRE(results_of(branched.db, false) == results_of(reference.db, false));
}

}  // namespace

TEST_CASE("Branched compactions end with the bits and rows of compactions run from step 0", "[shared][run]") {
  const fs::path dir = scratch_dir("shared_equal");
  const Ran ref = run_campaign(dir, "unbranched", false);
  const Ran br = run_campaign(dir, "branched", true);
  require_same_as_unbranched(br, ref);

  // Both plastic jobs really branched, mid-way, and their shared rows are
  // marked: every row up to the branch step and none after it.
  gp::store::Store s = gp::store::Store::open(br.db.string(), gp::store::OpenMode::read_only);
  const std::string trunk = trunk_of(br.db);
  const auto jobs = s.query(
      "SELECT j.id, j.branched_from, j.branch_step, (SELECT MAX(step) FROM timeseries WHERE job_id = j.id) "
      "FROM jobs j WHERE kind = 'compact' AND eps_p < 1.0");
  REQUIRE(jobs.rows.size() == 2);
  for (const auto& r : jobs.rows) {
    INFO("job " << r[0].value);
    CHECK(r[1].value == trunk);
    const long long step = std::stoll(r[2].value), last = std::stoll(r[3].value);
    CHECK(step > 0);
    CHECK(step < last);
  }
  // The shared steps are not computed again: fewer particle-steps in all.
  CHECK(count(br.db, "SELECT SUM(particle_steps) FROM jobs WHERE kind = 'compact'") <
        count(ref.db, "SELECT SUM(particle_steps) FROM jobs WHERE kind = 'compact'"));
  CHECK(count(br.db,
              "SELECT COUNT(*) FROM jobs j WHERE kind = 'compact' AND branch_step IS NOT NULL AND "
              "(SELECT COUNT(*) FROM timeseries WHERE job_id = j.id AND shared_from IS NOT NULL) = "
              "(SELECT COUNT(*) FROM timeseries WHERE job_id = j.id AND step <= j.branch_step)") == 2);
  CHECK(count(br.db,
              "SELECT COUNT(*) FROM timeseries t JOIN jobs j ON j.id = t.job_id "
              "WHERE t.shared_from IS NOT NULL AND t.step > j.branch_step") == 0);
}

TEST_CASE(
    "A branch added to the sweep after its trunk finished starts from the trunk's state below its eps_p - with the "
    "bits of a run from step 0",
    "[shared][run]") {
  const fs::path dir = scratch_dir("shared_added");
  const Ran ref = run_campaign(dir, "unbranched", false, "", "[1.0, 0.1, 0.05]");
  // the sweep run first without 0.05, then with it, in the same work directory
  run_campaign(dir, "added", true, "", "[1.0, 0.1]", "before");
  const Ran added = run_campaign(dir, "added", true, "", "[1.0, 0.1, 0.05]", "after");
  require_same_as_unbranched(added, ref);

  // The added job branched off the finished trunk, no later than where the
  // trunk's largest bond strain passed 0.03 (the ladder's step below 0.05),
  // and its shared rows are marked.
  gp::store::Store s = gp::store::Store::open(added.db.string(), gp::store::OpenMode::read_only);
  const std::string trunk = trunk_of(added.db);
  const auto job = s.query("SELECT id, branched_from, branch_step FROM jobs WHERE kind = 'compact' AND eps_p = 0.05");
  REQUIRE(job.rows.size() == 1);
  const std::string id = job.rows[0][0].value;
  CHECK(job.rows[0][1].value == trunk);
  const long long step = std::stoll(job.rows[0][2].value);
  CHECK(step > 0);
  // every row of the trunk up to the branch step had its largest bond strain
  // <= 0.03 (the watched maximum, over every force call, is at least that)
  const long long last_below =
      count(added.db, "SELECT MAX(step) FROM timeseries t WHERE job_id = '" + trunk +
                          "' AND NOT EXISTS (SELECT 1 FROM timeseries u WHERE u.job_id = t.job_id "
                          "AND u.step <= t.step AND u.max_strain > 0.03)");
  CHECK(step <= last_below);
  CHECK(count(added.db, "SELECT COUNT(*) FROM timeseries WHERE job_id = '" + id + "' AND shared_from = '" + trunk +
                            "'") == count(added.db, "SELECT COUNT(*) FROM timeseries WHERE job_id = '" + id +
                                                        "' AND step <= " + std::to_string(step)));
  // fewer particle-steps than the same job run from step 0
  CHECK(count(added.db, "SELECT particle_steps FROM jobs WHERE id = '" + id + "'") <
        count(ref.db, "SELECT particle_steps FROM jobs WHERE kind = 'compact' AND eps_p = 0.05"));
}

TEST_CASE("Killing the trunk at random steps and resuming still gives the bits of runs from step 0", "[shared][run]") {
  const fs::path dir = scratch_dir("shared_kill");
  const Ran ref = run_campaign(dir, "unbranched", false);
  const fs::path file = write_campaign(dir, grain_campaign(true), "killed.yaml");
  const fs::path work = dir / "killed";
  const std::string trunk = trunk_of(ref.db);
  // Three kills at random steps of the trunk (seeded: the same in every run),
  // before, between and after the branch points (about 8,000 and 11,000).
  std::mt19937_64 g(2026);
  std::vector<long long> kills;
  for (auto [lo, hi] : {std::pair{1000, 7000}, std::pair{8500, 10500}, std::pair{12000, 16000}})
    kills.push_back(lo + (long long)(g() % std::uint64_t(hi - lo)));
  for (long long k : kills) {
    INFO("killed at step " << k);
    REQUIRE(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1",
                       "GRAINPRESS_TEST_KILL_AT=step:" + std::to_string(k) + "@" + trunk) == -1);
  }
  REQUIRE(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1") == 0);
  require_same_as_unbranched({work, work / "results.sqlite"}, ref);
}

TEST_CASE("A branch killed after its own checkpoints resumes to the same bits", "[shared][run]") {
  const fs::path dir = scratch_dir("shared_branch_kill");
  const Ran ref = run_campaign(dir, "unbranched", false);
  const fs::path file = write_campaign(dir, grain_campaign(true), "killed.yaml");
  const fs::path work = dir / "killed";
  // The eps_p = 0.02 branch starts near step 8,000 and checkpoints every 0.01
  // of strain (~500 steps): killed at 12,345 it has checkpoints of its own.
  gp::store::Store s = gp::store::Store::open(ref.db.string(), gp::store::OpenMode::read_only);
  const std::string branch =
      s.query("SELECT id FROM jobs WHERE kind = 'compact' AND eps_p = 0.02").rows.at(0).at(0).value;
  REQUIRE(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1",
                     "GRAINPRESS_TEST_KILL_AT=step:12345@" + branch) == -1);
  const fs::path db = work / "results.sqlite";
  REQUIRE(count(db, "SELECT COUNT(*) FROM checkpoints WHERE job_id = '" + branch +
                        "' AND step > "
                        "(SELECT branch_step FROM jobs WHERE id = '" +
                        branch + "')") > 0);
  REQUIRE(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1") == 0);
  require_same_as_unbranched({work, db}, ref);
}

TEST_CASE("grainpress plan shows the branch structure - status shows the branches waiting for their trunk",
          "[shared][cli]") {
  const fs::path dir = scratch_dir("shared_cli");
  const fs::path file = write_campaign(dir, grain_campaign(true), "branchy.yaml");
  const std::string plan = output_of("plan " + file.string());
  INFO(plan);
  CHECK(plan.find("share_trajectories: on: 2 compaction(s) branch off") != std::string::npos);
  CHECK(plan.find("particle-steps") != std::string::npos);
  CHECK(plan.find("trunk ") != std::string::npos);
  CHECK(plan.find("branch ") != std::string::npos);
  const std::string off = output_of("plan " + write_campaign(dir, grain_campaign(false), "off.yaml").string());
  CHECK(off.find("share_trajectories: off") != std::string::npos);

  // Killed in the trunk before any branch point: both branches wait.
  const fs::path work = dir / "w";
  const std::string trunk = [&] {
    const std::string p = plan.substr(plan.find("trunk ") + 6, 16);
    return p;
  }();
  REQUIRE(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1",
                     "GRAINPRESS_TEST_KILL_AT=step:2000@" + trunk) == -1);
  const std::string status = output_of("status --db " + (work / "results.sqlite").string());
  INFO(status);
  CHECK(count(work / "results.sqlite", "SELECT COUNT(*) FROM jobs WHERE status = 'waiting'") == 2);
  CHECK(status.find("2 waiting") != std::string::npos);
  CHECK(status.find("waiting for the trunk") != std::string::npos);
}

TEST_CASE("Under mpirun a branch starts on another rank once its branch point is reached - with the same bits",
          "[shared][mpi]") {
  const fs::path dir = scratch_dir("shared_mpi");
  const Ran ref = run_campaign(dir, "unbranched", false);
  const fs::path file = write_campaign(dir, grain_campaign(true), "mpi.yaml");
  const fs::path work = dir / "mpi";
  // Rank 0 schedules, ranks 1 and 2 run jobs (see tests/test_mpi.cpp for the options).
  const std::string cmd =
      "ASAN_OPTIONS=detect_leaks=0 mpirun --allow-run-as-root --oversubscribe -x ASAN_OPTIONS -np 3 " +
      std::string(GP_BINARY) + " run " + file.string() + " --workdir " + work.string() + " >" +
      (dir / "mpi.log").string() + " 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  const fs::path db = work / "results.sqlite";
  require_same_as_unbranched({work, db}, ref);
  // The first branch ran beside its trunk: it started before the trunk
  // finished, on the other worker rank.
  const std::string trunk = trunk_of(db);
  CHECK(count(db, "SELECT COUNT(*) FROM jobs b, jobs t WHERE t.id = '" + trunk +
                      "' AND b.branched_from = t.id AND b.started < t.finished AND b.rank <> t.rank") >= 1);
}
