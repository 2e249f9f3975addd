// Nothing silently wrong after a fault (issue 25): a kill, a damaged or lost
// file, an edited target list each end in the rows of an uninterrupted run,
// or in a refusal that names what is wrong. The tiny bulk campaign of
// campaign_fixture.hpp (~270 particles, 1,500 steps, about a second a run):
// eps_p 1.0 is the trunk, 0.02 branches off it near step 450, and the trunk
// keeps ladder states for 1e-3, 3e-3 and 1e-2.
#include <catch2/catch.hpp>

#include <cstring>
#include <string>

#include "campaign/checkpoint/checkpoint.hpp"
#include "campaign/plan/plan.hpp"
#include "campaign/spec/load_campaign.hpp"
#include "campaign_fixture.hpp"

namespace {

using namespace gp_test;

std::string campaign_text(const std::string& eps_p, bool share, const std::string& targets = "[0.665, 0.68]") {
  std::string t = tiny_campaign_text(eps_p, targets);
  if (!share) t.replace(0, std::strlen("name: tiny\n"), "name: tiny\nshare_trajectories: false\n");
  return t;
}

// Runs the campaign text in `work` (serial, one thread); returns the exit status (-1: killed).
int run(const fs::path& dir, const fs::path& work, const std::string& text, const std::string& file,
        const std::string& env = "") {
  const fs::path f = write_campaign(dir, text, file + ".yaml");
  return grainpress("run " + f.string() + " --workdir " + work.string() + " --threads 1", env);
}

std::string value_of(const fs::path& db, const std::string& sql) {
  gp::store::Store s = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
  const auto r = s.query(sql);
  return r.rows.empty() || r.rows[0].empty() ? std::string() : r.rows[0][0].value;
}

std::string compaction_id(const fs::path& db, const std::string& eps_p) {
  return value_of(db, "SELECT id FROM jobs WHERE kind = 'compact' AND eps_p = " + eps_p);
}

// Cuts a file to half its size, as a full disk or a broken copy would.
void damage(const fs::path& f) {
  REQUIRE(fs::exists(f));
  fs::resize_file(f, fs::file_size(f) / 2);
}

bool warned_about(const fs::path& db, const std::string& what) {
  return count(db, "SELECT COUNT(*) FROM events WHERE level = 'warn' AND instr(message, '" + what + "') > 0") > 0;
}

std::int64_t step_of(const fs::path& f) { return gp::checkpoint::read_checkpoint(f).system.step; }

bool same_state(const fs::path& a, const fs::path& b) {
  const gp::System x = gp::checkpoint::read_checkpoint(a).system, y = gp::checkpoint::read_checkpoint(b).system;
  return x.step == y.step && same_bits(x.particles.x, y.particles.x) && same_bits(x.particles.v, y.particles.v) &&
         same_bits(x.particles.f, y.particles.f) && same_bits(x.bonds.r0, y.bonds.r0) &&
         same_bits(x.bonds.e_p, y.bonds.e_p) && std::memcmp(&x.box, &y.box, sizeof x.box) == 0;
}

}  // namespace

TEST_CASE(
    "A trunk resumed after its branch point keeps its ladder states - a branch added later gets the rows of a run from "
    "step 0",
    "[resume][run]") {
  const fs::path dir = scratch_dir("resume_watch");
  const fs::path ref = dir / "ref", work = dir / "work";
  REQUIRE(run(dir, ref, campaign_text("[1.0, 0.02, 0.002]", false), "ref") == 0);
  const std::string trunk = compaction_id(ref / "results.sqlite", "1.0");
  // Killed at step 800: past the 0.02 branch point (~450), where the trunk
  // stopped watching, and past its checkpoint at step 750.
  REQUIRE(run(dir, work, campaign_text("[1.0, 0.02]", true), "before", "GRAINPRESS_TEST_KILL_AT=step:800@" + trunk) ==
          -1);
  std::map<std::string, std::int64_t> ladder;
  for (const auto& e : fs::directory_iterator(work / "branches"))
    if (e.path().filename().string().find(".strain") != std::string::npos)
      ladder[e.path().string()] = step_of(e.path());
  REQUIRE(ladder.size() == 3);
  REQUIRE(run(dir, work, campaign_text("[1.0, 0.02]", true), "before") == 0);
  for (const auto& [f, step] : ladder) {
    INFO(f);
    CHECK(step_of(f) == step);  // not overwritten by the resumed trunk
  }
  REQUIRE(run(dir, work, campaign_text("[1.0, 0.02, 0.002]", true), "after") == 0);
  CHECK(results_of(work / "results.sqlite", false) == results_of(ref / "results.sqlite", false));
  const fs::path db = work / "results.sqlite";
  CHECK(value_of(db, "SELECT branched_from FROM jobs WHERE kind = 'compact' AND eps_p = 0.002") == trunk);
}

TEST_CASE(
    "A damaged branch state is reported and the branch recomputed below its eps_p - with the rows of an uninterrupted "
    "run",
    "[resume][run]") {
  const fs::path dir = scratch_dir("resume_branch_damaged");
  const fs::path ref = dir / "ref", work = dir / "work";
  REQUIRE(run(dir, ref, campaign_text("[1.0, 0.02]", false), "ref") == 0);
  const std::string trunk = compaction_id(ref / "results.sqlite", "1.0");
  const std::string branch = compaction_id(ref / "results.sqlite", "0.02");
  // The trunk released the branch (its state written) and was killed before the branch ran.
  REQUIRE(run(dir, work, campaign_text("[1.0, 0.02]", true), "c", "GRAINPRESS_TEST_KILL_AT=step:800@" + trunk) == -1);
  const fs::path bp = work / "branches" / (branch + ".h5");
  damage(bp);
  REQUIRE(run(dir, work, campaign_text("[1.0, 0.02]", true), "c") == 0);
  const fs::path db = work / "results.sqlite";
  CHECK(results_of(db, false) == results_of(ref / "results.sqlite", false));
  CHECK(warned_about(db, bp.string()));
  // It started from the trunk's ladder state for 0.01, at or before the branch point it lost.
  const long long step = std::stoll(value_of(db, "SELECT branch_step FROM jobs WHERE id = '" + branch + "'"));
  CHECK(step <= std::stoll(value_of(ref / "results.sqlite",
                                    "SELECT MAX(step) FROM timeseries t WHERE job_id = '" + trunk +
                                        "' AND NOT EXISTS (SELECT 1 FROM timeseries u WHERE u.job_id = t.job_id "
                                        "AND u.step <= t.step AND u.max_strain > 0.01)")));
}

TEST_CASE(
    "A target inserted below where the compaction is fails its measurement with the reason - the other targets keep "
    "the rows of an uninterrupted run",
    "[resume][run]") {
  const fs::path dir = scratch_dir("resume_targets");
  const fs::path ref = dir / "ref", work = dir / "work";
  REQUIRE(run(dir, ref, campaign_text("[1.0]", false, "[0.665, 0.68, 0.69]"), "ref") == 0);
  const fs::path rdb = ref / "results.sqlite";
  const std::string id = compaction_id(rdb, "1.0");
  // Killed at step 1100, resumed from step 1000: 0.68 is behind it, 0.69 ahead.
  REQUIRE(std::stod(value_of(rdb, "SELECT MAX(phi) FROM timeseries WHERE step <= 1000")) >= 0.68);
  REQUIRE(std::stod(value_of(rdb, "SELECT MAX(phi) FROM timeseries WHERE step <= 1000")) < 0.69);
  REQUIRE(run(dir, work, campaign_text("[1.0]", false, "[0.665, 0.69]"), "a",
              "GRAINPRESS_TEST_KILL_AT=step:1100@" + id) == -1);
  REQUIRE(run(dir, work, campaign_text("[1.0]", false, "[0.665, 0.68, 0.69]"), "b") == 1);  // one job failed
  const fs::path db = work / "results.sqlite";
  auto rows = [](const fs::path& d) {
    gp::store::Store s = gp::store::Store::open(d.string(), gp::store::OpenMode::read_only);
    return gp::cli::to_csv(s.query("SELECT * FROM timeseries ORDER BY job_id, step")) +
           gp::cli::to_csv(s.query("SELECT job_id, target_phi, step, strain, phi, phi_err, pressure, K_P, G_P, nu_P, "
                                   "frac_plastic, mean_strain, rms_strain, max_strain FROM measurements "
                                   "WHERE target_phi <> 0.68 ORDER BY job_id, target_phi")) +
           gp::cli::to_csv(
               s.query("SELECT * FROM histograms WHERE target_phi <> 0.68 ORDER BY job_id, target_phi, kind, bin_lo"));
  };
  CHECK(rows(db) == rows(rdb));
  CHECK(count(db, "SELECT COUNT(*) FROM measurements WHERE target_phi = 0.68") == 0);
  const std::string error = value_of(db, "SELECT error FROM jobs WHERE kind = 'measure' AND status = 'failed'");
  INFO(error);
  CHECK(error.find("phi 0.680000") != std::string::npos);
  CHECK(error.find("already passed it") != std::string::npos);
  CHECK(error.find("when the target was added") != std::string::npos);
  CHECK(count(db, "SELECT COUNT(*) FROM jobs WHERE kind = 'measure' AND status = 'done'") == 2);
}

TEST_CASE("A changed rate schedule or stop makes the compaction another job - the checkpoint policy does not",
          "[resume][plan]") {
  const fs::path dir = scratch_dir("resume_schedule");
  auto compaction = [&](const std::string& text, const std::string& name) {
    for (const auto& j :
         gp::campaign::make_plan(gp::campaign::load_campaign(write_campaign(dir, text, name).string())).jobs)
      if (j.kind == gp::store::JobKind::compact) return j.id;
    return std::string();
  };
  const std::string base = tiny_campaign_text("[1.0]");
  auto edited = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    const auto at = t.find(from);
    REQUIRE(at != std::string::npos);
    return t.replace(at, from.size(), to);
  };
  const std::string id = compaction(base, "base.yaml");
  CHECK(compaction(edited("- {rate: 2.0e-4}", "- {rate: 2.0e-4, until_strain: 0.01}\n    - {rate: 1.0e-4}"),
                   "seg.yaml") != id);
  CHECK(compaction(edited("- {rate: 2.0e-4}", "- {rate: 2.0e-4, until_phi: 0.67}\n    - {rate: 1.0e-4}"), "phi.yaml") !=
        id);
  CHECK(compaction(edited("volumetric_strain: 0.09", "volumetric_strain: 0.08"), "stop.yaml") != id);
  CHECK(compaction(edited("thermo_every: 50", "thermo_every: 100"), "rows.yaml") != id);
  // every_strain only moves where checkpoints are written, never the bits
  CHECK(compaction(edited("every_strain: 0.005", "every_strain: 0.01"), "ckpt.yaml") == id);
}

TEST_CASE(
    "A damaged or lost target state is recomputed by its measurement - with the bits and rows of an uninterrupted run",
    "[resume][run]") {
  const fs::path dir = scratch_dir("resume_target_lost");
  const fs::path ref = dir / "ref", work = dir / "work";
  const std::string text = campaign_text("[1.0]", false);
  REQUIRE(run(dir, ref, text, "c") == 0);
  const std::string id = compaction_id(ref / "results.sqlite", "1.0");
  // Killed at step 1450, after both targets (phi 0.665 and 0.68, by step ~750)
  // and before the measurements; resumed from step 1250, so the compaction
  // does not pass them again.
  REQUIRE(run(dir, work, text, "c", "GRAINPRESS_TEST_KILL_AT=step:1450@" + id) == -1);
  const fs::path damaged = work / "targets" / gp::campaign::target_file_name(id, 0.665);
  const fs::path lost = work / "targets" / gp::campaign::target_file_name(id, 0.68);
  damage(damaged);
  REQUIRE(fs::remove(lost));
  REQUIRE(run(dir, work, text, "c") == 0);
  const fs::path db = work / "results.sqlite";
  CHECK(results_of(db) == results_of(ref / "results.sqlite"));
  CHECK(warned_about(db, damaged.string()));
  CHECK(warned_about(db, lost.string() + " is missing"));
  CHECK(same_state(damaged, ref / "targets" / damaged.filename()));
  CHECK(same_state(lost, ref / "targets" / lost.filename()));
}

TEST_CASE("A damaged scene file is rebuilt with the same bits when a compaction starts from it", "[resume][run]") {
  const fs::path dir = scratch_dir("resume_scene");
  const fs::path ref = dir / "ref", work = dir / "work";
  REQUIRE(run(dir, ref, campaign_text("[1.0, 0.02]", false), "ref") == 0);
  REQUIRE(run(dir, work, campaign_text("[1.0]", false), "a") == 0);
  // The build is done; the compaction added next starts from the (damaged) scene.
  const std::string build = value_of(work / "results.sqlite", "SELECT id FROM jobs WHERE kind = 'build'");
  const fs::path scene = work / "scenes" / (build + ".h5");
  damage(scene);
  REQUIRE(run(dir, work, campaign_text("[1.0, 0.02]", false), "b") == 0);
  const fs::path db = work / "results.sqlite";
  CHECK(results_of(db) == results_of(ref / "results.sqlite"));
  CHECK(warned_about(db, scene.string()));
  CHECK(same_state(scene, ref / "scenes" / scene.filename()));
}

TEST_CASE(
    "Branches added while a resumed trunk no longer watches start from its kept states - with the rows of runs from "
    "step 0",
    "[resume][run]") {
  const fs::path dir = scratch_dir("resume_added_midway");
  const fs::path ref = dir / "ref", work = dir / "work";
  REQUIRE(run(dir, ref, campaign_text("[1.0, 0.02, 0.002, 0.05]", false), "ref") == 0);
  const std::string trunk = compaction_id(ref / "results.sqlite", "1.0");
  // Killed past the 0.02 branch point, where the watch stopped; resumed with
  // one branch below and one above the watched maximum it had then.
  REQUIRE(run(dir, work, campaign_text("[1.0, 0.02]", true), "before", "GRAINPRESS_TEST_KILL_AT=step:800@" + trunk) ==
          -1);
  REQUIRE(run(dir, work, campaign_text("[1.0, 0.02, 0.002, 0.05]", true), "after") == 0);
  const fs::path db = work / "results.sqlite";
  CHECK(results_of(db, false) == results_of(ref / "results.sqlite", false));
  CHECK(value_of(db, "SELECT branched_from FROM jobs WHERE kind = 'compact' AND eps_p = 0.002") == trunk);
  CHECK(value_of(db, "SELECT branched_from FROM jobs WHERE kind = 'compact' AND eps_p = 0.05") == trunk);
}

TEST_CASE(
    "A lost target state is recomputed from the compaction's newest checkpoint before its row - with the same bits",
    "[resume][run]") {
  const fs::path dir = scratch_dir("resume_target_from_checkpoint");
  const fs::path ref = dir / "ref", work = dir / "work";
  std::string text = campaign_text("[1.0]", false);
  text.replace(text.find("keep: 3"), 7, "keep: 20");  // every checkpoint kept (every 250 steps)
  REQUIRE(run(dir, ref, text, "c") == 0);
  const fs::path rdb = ref / "results.sqlite";
  const std::string id = compaction_id(rdb, "1.0");
  REQUIRE(run(dir, work, text, "c", "GRAINPRESS_TEST_KILL_AT=step:1450@" + id) == -1);
  const fs::path lost = work / "targets" / gp::campaign::target_file_name(id, 0.68);
  const std::int64_t row = step_of(lost);
  REQUIRE(fs::remove(lost));
  REQUIRE(run(dir, work, text, "c") == 0);
  const fs::path db = work / "results.sqlite";
  CHECK(results_of(db) == results_of(rdb));
  CHECK(same_state(lost, ref / "targets" / lost.filename()));
  // from the checkpoint at the last multiple of 250 steps before the target's row
  const std::int64_t from = (row - 1) / 250 * 250;
  CHECK(count(db,
              "SELECT COUNT(*) FROM events WHERE instr(message, 'recomputing the state at target phi 0.680000 from "
              "the checkpoint at step " +
                  std::to_string(from) + "') > 0") == 1);
}

TEST_CASE(
    "A damaged branch state is written again by a trunk resumed before the branch point - with the rows of an "
    "uninterrupted run",
    "[resume][run]") {
  const fs::path dir = scratch_dir("resume_branch_rewritten");
  const fs::path ref = dir / "ref", work = dir / "work";
  REQUIRE(run(dir, ref, campaign_text("[1.0, 0.02]", false), "ref") == 0);
  const std::string trunk = compaction_id(ref / "results.sqlite", "1.0");
  const std::string branch = compaction_id(ref / "results.sqlite", "0.02");
  REQUIRE(run(dir, work, campaign_text("[1.0, 0.02]", true), "c", "GRAINPRESS_TEST_KILL_AT=step:800@" + trunk) == -1);
  const fs::path bp = work / "branches" / (branch + ".h5");
  const std::int64_t branch_step = step_of(bp);
  damage(bp);
  // The trunk's checkpoints past the branch point damaged too: it resumes
  // before it (step 250), where its watch is still exact.
  for (const auto& e : gp::checkpoint::CheckpointSet(work / "checkpoints", trunk).list())
    if (e.step > branch_step) damage(e.path);
  REQUIRE(run(dir, work, campaign_text("[1.0, 0.02]", true), "c") == 0);
  const fs::path db = work / "results.sqlite";
  CHECK(results_of(db, false) == results_of(ref / "results.sqlite", false));
  CHECK(warned_about(db, bp.string()));
  CHECK(step_of(bp) == branch_step);  // branched off again where it first did
  CHECK(value_of(db, "SELECT branch_step FROM jobs WHERE id = '" + branch + "'") == std::to_string(branch_step));
}

TEST_CASE(
    "Checkpoints taken by the clock at every stretch resume with the watch - a branch added later gets the rows of a "
    "run from step 0",
    "[resume][run]") {
  const fs::path dir = scratch_dir("resume_watch_clock");
  const fs::path ref = dir / "ref", work = dir / "work";
  auto text = [](const std::string& eps_p) {
    return tiny_campaign_text(eps_p, "[0.665, 0.68]", 1e-6);  // a checkpoint after every stretch (<= 50 steps)
  };
  REQUIRE(run(dir, ref, campaign_text("[1.0, 0.02, 0.002]", false), "ref") == 0);
  const std::string trunk = compaction_id(ref / "results.sqlite", "1.0");
  REQUIRE(run(dir, work, text("[1.0, 0.02]"), "before", "GRAINPRESS_TEST_KILL_AT=step:800@" + trunk) == -1);
  REQUIRE(run(dir, work, text("[1.0, 0.02]"), "before") == 0);
  REQUIRE(run(dir, work, text("[1.0, 0.02, 0.002]"), "after") == 0);
  CHECK(results_of(work / "results.sqlite", false) == results_of(ref / "results.sqlite", false));
}
