// The planner: job ids are hashes of canonical parameters, so an extended
// campaign keeps every old id, and ids do not depend on the process.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "campaign/plan/plan.hpp"
#include "campaign/spec/load_campaign.hpp"
#include "campaign_fixture.hpp"

using namespace gp::campaign;
using gp::store::JobKind;

namespace {
std::set<std::string> ids(const Plan& p) {
  std::set<std::string> s;
  for (const auto& j : p.jobs) s.insert(j.id);
  return s;
}
}  // namespace

TEST_CASE("FNV-1a 64 matches its published test vectors", "[plan]") {
  // Test vectors from the FNV reference (Fowler, Noll, Vo; isthe.com/chongo/tech/comp/fnv).
  CHECK(fnv1a64("") == 0xcbf29ce484222325ull);
  CHECK(fnv1a64("a") == 0xaf63dc4c8601ec8cull);
  CHECK(fnv1a64("foobar") == 0x85944171f73967e8ull);
  CHECK(job_id_of("a") == "af63dc4c8601ec8c");
}

TEST_CASE("A campaign with one more eps_p keeps every job id of the original", "[plan]") {
  const auto dir = gp_test::scratch_dir("plan_extend");
  const Plan a =
      make_plan(load_campaign(gp_test::write_campaign(dir, gp_test::tiny_campaign_text("[1.0, 0.02]"), "a.yaml")));
  const Plan b = make_plan(
      load_campaign(gp_test::write_campaign(dir, gp_test::tiny_campaign_text("[0.05, 1.0, 0.02]"), "b.yaml")));
  // 1 build + 2 compactions x (1 + 2 targets); the extension adds one compaction and its 2 measurements.
  CHECK(a.jobs.size() == 7);
  CHECK(b.jobs.size() == 10);
  const auto ia = ids(a), ib = ids(b);
  for (const auto& id : ia) CHECK(ib.count(id) == 1);
  CHECK(ia.size() == a.jobs.size());  // no two jobs share an id
  // Graph shape: every compaction's parent is the one build, every measurement's a compaction.
  for (const auto& j : b.jobs) {
    if (j.kind == JobKind::build) CHECK(j.parent.empty());
    else REQUIRE(b.find(j.parent) != nullptr);
    if (j.kind == JobKind::compact) CHECK(b.find(j.parent)->kind == JobKind::build);
    if (j.kind == JobKind::measure) CHECK(b.find(j.parent)->kind == JobKind::compact);
  }
}

TEST_CASE("Job ids are the same in another process", "[plan]") {
  const auto dir = gp_test::scratch_dir("plan_process");
  const auto file = gp_test::write_campaign(dir, gp_test::tiny_campaign_text("[1.0, 0.02]"));
  const std::string out = (dir / "plan.txt").string();
  REQUIRE(std::system((std::string(GP_BINARY) + " plan " + file.string() + " > " + out).c_str()) == 0);
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& j : make_plan(load_campaign(file.string())).jobs) CHECK(text.find(j.id) != std::string::npos);
}

TEST_CASE("The cost of a compaction follows its rate schedule and stop strain", "[plan]") {
  const auto dir = gp_test::scratch_dir("plan_cost");
  const Plan p = make_plan(load_campaign(gp_test::write_campaign(dir, gp_test::tiny_campaign_text("[1.0]"))));
  for (const auto& j : p.jobs) {
    if (j.kind != JobKind::compact) continue;
    // stop at volumetric strain 0.09 = per-edge 0.03, at 2e-4 / tau and dt 0.1: 0.03 / 2e-5 = 1500 steps
    CHECK(j.strain == Approx(0.03).epsilon(1e-12));
    CHECK(j.steps == 1500);
    CHECK(j.particle_steps == Approx(j.particles * 1500));
    CHECK(j.particles == std::round(1.23 * 216));
  }
}

TEST_CASE("Variants that differ only in what they measure share one compaction and each get their measurements",
          "[plan]") {
  const auto dir = gp_test::scratch_dir("plan_measure_variants");
  // Two eps_p (so also a shared trajectory) and a sweep of the phi points
  // and of the targets: one compaction per eps_p, measured three ways.
  std::string text = gp_test::tiny_campaign_text("[1.0, 0.02]");
  text.replace(text.find("  seeds: [3]\n"), 13,
               "  seeds: [3]\n  combine: one_at_a_time\n  parameters:\n    measure.phi.points: [1.0e5]\n"
               "    measure.targets: [[0.67]]\n");
  const Plan p = make_plan(load_campaign(gp_test::write_campaign(dir, text)));
  std::size_t compactions = 0, measurements = 0, by_measurement = 0;
  for (const auto& j : p.jobs) {
    if (j.kind == JobKind::compact) {
      ++compactions;
      // the union of the targets: 0.665 and 0.68 of the base, 0.67 of the third variant
      CHECK(j.targets == std::vector<double>{0.665, 0.67, 0.68});
    }
    if (j.kind == JobKind::measure) {
      ++measurements;
      by_measurement += j.rows_by_measurement;
    }
  }
  CHECK(compactions == 2);
  // per compaction: base 2 targets, phi-points variant 2, targets variant 1
  CHECK(measurements == 2 * 5);
  CHECK(by_measurement == 2 * 3);
  CHECK(ids(p).size() == p.jobs.size());
  // each compaction is followed by its own measurements
  for (std::size_t k = 0; k < p.jobs.size(); ++k)
    if (p.jobs[k].kind == JobKind::measure) {
      std::size_t c = k;
      while (p.jobs[c].kind == JobKind::measure) --c;
      CHECK(p.jobs[c].id == p.jobs[k].parent);
    }
}

TEST_CASE("The quick start's job ids are the ones its databases hold", "[plan]") {
  // The ids `grainpress plan campaigns/quickstart.yaml` printed before the
  // schedule had for_strain (commit c3b2a88). A job's results are stored
  // under its id: a change of the canonical strings that moves these orphans
  // every database made so far, so it must be deliberate (a new format tag in
  // campaign/spec/canonical.cpp), not a side effect. Editing quickstart.yaml
  // itself moves them too.
  const std::set<std::string> expected = {
      "246e7ead8b56a05f", "c1c137f4c06714e7", "04e9b9e198d1ec84", "b659c4ee534ab2b9", "c21818e8233003d5",
      "376323d9c31fa82c", "cfeb432ff17e5f1b", "68f0d18458e999b4", "fd1cfcc302dba092", "580257dfd7dc4b26",
      "67901fdc613100b2", "49bed0dd1731243f", "8e672de451c2e30b"};
  const std::filesystem::path file = std::filesystem::path(GP_TEST_DIR).parent_path() / "campaigns" / "quickstart.yaml";
  CHECK(ids(make_plan(load_campaign(file.string()))) == expected);
}

// The compaction jobs planned for the tiny campaign with its one schedule
// segment replaced by `schedule` (YAML lines).
std::vector<PlannedJob> compactions_with_schedule(const std::string& name, const std::string& schedule) {
  std::string text = gp_test::tiny_campaign_text("[1.0]");
  const std::string seg = "    - {rate: 2.0e-4}\n";
  text.replace(text.find(seg), seg.size(), schedule);
  const Plan p = make_plan(load_campaign(gp_test::write_campaign(gp_test::scratch_dir(name), text)));
  std::vector<PlannedJob> out;
  for (const auto& j : p.jobs)
    if (j.kind == JobKind::compact) out.push_back(j);
  REQUIRE_FALSE(out.empty());
  return out;
}

TEST_CASE("The cost of a compaction counts for_strain segments from where they start", "[plan]") {
  SECTION("after an until_strain segment") {
    for (const auto& j : compactions_with_schedule("plan_for_strain_a",
                                                   "    - {rate: 2.0e-4, until_strain: 0.01}\n"
                                                   "    - {rate: 1.0e-4, for_strain: 0.005}\n"
                                                   "    - {rate: 2.0e-4}\n")) {
      // dt 0.1, stop at per-edge 0.03: 0.01 / 2e-5 + 0.005 / 1e-5 + (0.03 - 0.015) / 2e-5 = 500 + 500 + 750
      // steps; the sum carries ~1e-13 of round-off, which the ceiling may turn into one step more.
      CHECK(j.strain == Approx(0.03).epsilon(1e-12));
      CHECK(j.steps >= 1750);
      CHECK(j.steps <= 1751);
    }
  }
  SECTION("after an until_phi segment: from the strain the planner expects that phi at") {
    for (const auto& j : compactions_with_schedule("plan_for_strain_b",
                                                   "    - {rate: 2.0e-4, until_phi: 0.66}\n"
                                                   "    - {rate: 1.0e-5, for_strain: 0.001}\n"
                                                   "    - {rate: 2.0e-4}\n")) {
      // The planner puts a bulk solid at phi 0.644 to start (plan.cpp), so phi 0.66 at per-edge
      // ln(0.66 / 0.644) / 3; then 0.001 at 1e-6 per step (1000 steps), the rest at 2e-5.
      const double e_phi = std::log(0.66 / 0.644) / 3.0;
      const double steps = e_phi / 2e-5 + 1000 + (0.03 - e_phi - 0.001) / 2e-5;
      CHECK(j.strain == Approx(0.03).epsilon(1e-12));
      CHECK(j.steps >= std::floor(steps));  // ceil of a sum with ~1e-13 round-off
      CHECK(j.steps <= std::ceil(steps) + 1);
    }
  }
}
