// Issue 23: the plan's cost of a particle-step from the database, a probe or
// the default figure, each said so (campaign/plan/cost.hpp).
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <regex>

#include "campaign/plan/cost.hpp"
#include "campaign/plan/plan.hpp"
#include "campaign/spec/load_campaign.hpp"
#include "campaign/store/database.hpp"
#include "campaign/store/store.hpp"
#include "campaign_fixture.hpp"

using namespace gp;
namespace fs = std::filesystem;

namespace {

struct Output {
  int status = -1;
  std::string text;  // stdout and stderr
};

// `grainpress ARGS` run in directory `cwd`.
Output grainpress_in(const fs::path& cwd, const std::string& args) {
  Output o;
  const std::string cmd = "cd '" + cwd.string() + "' && " + std::string(GP_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) o.text.append(buf, n);
  const int rc = pclose(p);
  o.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return o;
}

// The figure of the plan's "cost: N ns per particle-step, SOURCE" line and its source.
std::pair<double, std::string> cost_line(const std::string& plan) {
  const std::regex re("cost: ([0-9.]+) ns per particle-step, ([^\n]*)\n");
  std::smatch m;
  if (!std::regex_search(plan, m, re)) return {NAN, ""};
  return {std::stod(m[1]), m[2]};
}

// The plan's jobs in a database as `grainpress run` records them.
void record_plan(store::Store& s, const campaign::CampaignSpec& c, const campaign::Plan& plan) {
  const std::int64_t id = s.upsert_campaign({c.name, c.file, "spec"});
  for (const campaign::PlannedJob& j : plan.jobs) s.insert_job_if_absent(campaign::job_row(j, id));
}

std::vector<const campaign::PlannedJob*> of_kind(const campaign::Plan& plan, store::JobKind k) {
  std::vector<const campaign::PlannedJob*> out;
  for (const campaign::PlannedJob& j : plan.jobs)
    if (j.kind == k) out.push_back(&j);
  return out;
}

}  // namespace

TEST_CASE(
    "The plan's cost comes from the campaign's finished compactions in the database - the run's default one or --db",
    "[plan][cost]") {
  const fs::path dir = gp_test::scratch_dir("plan_cost_db");
  const fs::path file = gp_test::write_campaign(dir, gp_test::tiny_campaign_text("[1.0, 0.02]"));
  const campaign::CampaignSpec c = campaign::load_campaign(file.string());
  const campaign::Plan plan = campaign::make_plan(c);
  const auto compacts = of_kind(plan, store::JobKind::compact);
  REQUIRE(compacts.size() == 2);
  // Where `grainpress run tiny.yaml` keeps it when run in `dir`.
  const fs::path db = dir / "grainpress-work" / "tiny" / "results.sqlite";
  fs::create_directories(db.parent_path());
  {
    store::Store s = store::Store::open(db.string());
    record_plan(s, c, plan);
    // 4e7 + 6e7 particle-steps in 2 + 3 s: 50 ns each.
    s.start_job(compacts[0]->id, "h", 0);
    s.finish_job(compacts[0]->id, store::JobStatus::done, 2.0, 40'000'000);
    s.start_job(compacts[1]->id, "h", 0);
    s.finish_job(compacts[1]->id, store::JobStatus::done, 3.0, 60'000'000);
    // Not counted: a build (not a compaction), and a compaction of another campaign.
    const auto build = of_kind(plan, store::JobKind::build).at(0);
    s.start_job(build->id, "h", 0);
    s.finish_job(build->id, store::JobStatus::done, 100.0, 1);
    campaign::CampaignSpec other = c;
    other.name = "other";
    campaign::PlannedJob foreign = *compacts[0];
    foreign.id = "00000000000000ff";
    foreign.canonical = "gp-compaction-v1{campaign=other}";  // of the canonical grammar: params are its JSON
    foreign.parent.clear();
    s.insert_job_if_absent(campaign::job_row(foreign, s.upsert_campaign({"other", "other.yaml", "spec"})));
    s.start_job(foreign.id, "h", 0);
    s.finish_job(foreign.id, store::JobStatus::done, 1000.0, 1000);

    const std::optional<campaign::Cost> cost = campaign::cost_from_db(s, "tiny", db.string());
    REQUIRE(cost);
    CHECK(cost->ns_per_particle_step == Approx(50.0).epsilon(1e-12));  // 5 s / 1e8, rounding only
    CHECK(!campaign::cost_from_db(s, "no such campaign", db.string()));
  }
  for (const std::string& args : {std::string("plan tiny.yaml"), "plan tiny.yaml --db " + db.string()}) {
    const Output o = grainpress_in(dir, args);
    INFO(args << "\n" << o.text);
    REQUIRE(o.status == 0);
    const auto [ns, source] = cost_line(o.text);
    CHECK(ns == 50);
    CHECK(source.rfind("from 2 finished jobs in DB (", 0) == 0);
    CHECK(o.text.find("on one rank at 50 ns/particle-step") != std::string::npos);
  }
}

TEST_CASE(
    "A database with no finished compaction of the campaign gives no figure - the probe's is used and the reason said",
    "[plan][cost]") {
  const fs::path dir = gp_test::scratch_dir("plan_cost_none");
  const fs::path file = gp_test::write_campaign(dir, gp_test::tiny_campaign_text("[1.0]"));
  const campaign::CampaignSpec c = campaign::load_campaign(file.string());
  const campaign::Plan plan = campaign::make_plan(c);
  const fs::path db = dir / "r.sqlite";
  {
    store::Store s = store::Store::open(db.string());
    record_plan(s, c, plan);
    const auto j = of_kind(plan, store::JobKind::compact).at(0);
    s.start_job(j->id, "h", 0);
    s.finish_job(j->id, store::JobStatus::failed, 5.0, 1000, "an error");  // not done: not counted
    CHECK(!campaign::cost_from_db(s, "tiny", db.string()));
  }
  const Output o = grainpress_in(dir, "plan tiny.yaml --db r.sqlite --no-probe");
  INFO(o.text);
  REQUIRE(o.status == 0);
  CHECK(cost_line(o.text).second ==
        "default figure, not measured (--no-probe) (no finished compaction of campaign tiny in DB r.sqlite)");
}

TEST_CASE(
    "Without a database the plan's cost is timed by a probe of the scene on this machine - a figure within reason",
    "[plan][cost]") {
  const fs::path dir = gp_test::scratch_dir("plan_cost_probe");
  gp_test::write_campaign(dir, gp_test::tiny_campaign_text("[1.0, 0.02]"));
  const Output o = grainpress_in(dir, "plan tiny.yaml --threads 1");
  INFO(o.text);
  REQUIRE(o.status == 0);
  const auto [ns, source] = cost_line(o.text);
  // The tiny campaign's scene is a bulk solid of side 6 d (~270 particles): probed as itself.
  const std::regex re(
      "from a ([0-9.]+) s probe of a ([0-9]+)-particle bulk solid \\(the scene\\), 1 thread \\(([0-9]+) steps timed, "
      "median of ([0-9]+) rounds\\)");
  std::smatch m;
  REQUIRE(std::regex_match(source, m, re));
  // Within reason: bench_core's full model runs at 40-50 ns per
  // particle-step here on 2 threads, so ~100 ns on one; a row (20,000 phi
  // points at ~50 ns each, plan.cpp) every 50 steps adds 1 ms / 50 / 270 =
  // ~75 ns (~270 particles). A loaded machine may double it: 20 to 5,000 ns holds that with
  // room, and a timer in the wrong unit (factors of 1e3) or steps not
  // counted per particle (x 270) falls outside.
  CHECK(ns > 20);
  CHECK(ns < 5000);
  CHECK(std::stod(m[1]) < 10);                      // the probe's whole time, building included: seconds
  CHECK(std::abs(std::stod(m[2]) - 266) < 10);      // the scene's particles (the planner's estimate: 266)
  CHECK(std::stoi(m[3]) == campaign::probe_steps);  // 300 steps of 270 particles: far inside the time budget
  CHECK(std::stoi(m[4]) == campaign::probe_steps / campaign::probe_round_steps);
  CHECK(o.text.find("on one rank at " + std::to_string(int(ns)) + " ns/particle-step") != std::string::npos);
}

TEST_CASE("With --no-probe and no database the plan's cost is the default figure - said to be unmeasured",
          "[plan][cost]") {
  const fs::path dir = gp_test::scratch_dir("plan_cost_default");
  gp_test::write_campaign(dir, gp_test::tiny_campaign_text("[1.0]"));
  const Output o = grainpress_in(dir, "plan tiny.yaml --no-probe");
  INFO(o.text);
  REQUIRE(o.status == 0);
  const auto [ns, source] = cost_line(o.text);
  CHECK(ns == campaign::default_ns_per_particle_step);
  CHECK(source == "default figure, not measured (--no-probe)");
  // The wall time of each job is its particle-steps at that figure (make_plan's own).
  const campaign::Plan plan = campaign::make_plan(campaign::load_campaign((dir / "tiny.yaml").string()));
  for (const campaign::PlannedJob& j : plan.jobs)
    CHECK(j.wall_seconds == Approx(j.particle_steps * campaign::default_ns_per_particle_step * 1e-9).epsilon(1e-12));
}

TEST_CASE("A --db that does not exist is refused naming it", "[plan][cost]") {
  const fs::path dir = gp_test::scratch_dir("plan_cost_missing");
  gp_test::write_campaign(dir, gp_test::tiny_campaign_text("[1.0]"));
  const Output o = grainpress_in(dir, "plan tiny.yaml --db nowhere.sqlite");
  INFO(o.text);
  CHECK(o.status == 2);
  CHECK(o.text.find("--db nowhere.sqlite: no such database file") != std::string::npos);
  CHECK(!fs::exists(dir / "nowhere.sqlite"));
}

TEST_CASE("A probe that fails leaves the plan standing at the default figure - with the reason said", "[plan][cost]") {
  const fs::path dir = gp_test::scratch_dir("plan_cost_unstable");
  std::string text = gp_test::tiny_campaign_text("[1.0]", "[0.665, 0.68]", 900, "0.1");
  text.replace(text.find("dt: 0.1"), 7, "dt: 1.0");  // ten times the damped bonds' stability limit (~0.09 tau)
  gp_test::write_campaign(dir, text);
  const Output o = grainpress_in(dir, "plan tiny.yaml --threads 1");
  INFO(o.text);
  REQUIRE(o.status == 0);
  const auto [ns, source] = cost_line(o.text);
  CHECK(ns == campaign::default_ns_per_particle_step);
  CHECK(source.rfind("default figure, not measured (the probe failed: unstable at step ", 0) == 0);
}
