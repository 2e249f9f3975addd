// The runner: a campaign runs to completion once; an interrupted or killed
// run resumes to the same bits and the same database rows as one never
// interrupted; a damaged newest checkpoint is skipped with a warning.
#include <catch2/catch.hpp>
#include <cmath>

#include "campaign/run/jobs.hpp"
#include "campaign_fixture.hpp"

using namespace gp_test;

namespace {

// The uninterrupted reference of the fast tiny campaign, run once per process.
const fs::path& reference_workdir() {
  static const fs::path w = [] {
    const fs::path dir = scratch_dir("reference");
    const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]"));
    const int rc = grainpress("run " + file.string() + " --workdir " + (dir / "work").string() + " --threads 1");
    REQUIRE(rc == 0);
    return dir / "work";
  }();
  return w;
}

void resume_and_compare(const fs::path& file, const fs::path& work) {
  REQUIRE(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1") == 0);
  std::string why;
  CHECK(same_final_states(reference_workdir(), work, &why));
  INFO(why);
  CHECK(results_of(reference_workdir() / "results.sqlite") == results_of(work / "results.sqlite"));
}

}  // namespace

TEST_CASE("A campaign run to completion runs nothing again", "[run]") {
  const fs::path db = reference_workdir() / "results.sqlite";
  // 1 build + 2 compactions + 4 measurements, all done; 2 x (1500/50 + 1) rows.
  CHECK(count(db, "SELECT COUNT(*) FROM jobs WHERE status = 'done'") == 7);
  CHECK(count(db, "SELECT COUNT(*) FROM timeseries") == 2 * 31);
  // every row's tracked phi with its binomial error sqrt(phi (1 - phi) / N), N = tracking_points (to round-off)
  CHECK(count(db, "SELECT COUNT(*) FROM timeseries WHERE phi_points = " + std::to_string(gp::run::tracking_points) +
                      " AND abs(phi_err * phi_err * phi_points - phi * (1 - phi)) < 1e-12 * phi * (1 - phi)") ==
        2 * 31);
  CHECK(count(db, "SELECT COUNT(*) FROM measurements WHERE K_P > 0 AND G_P > 0") == 4);
  const std::int64_t attempts = count(db, "SELECT SUM(attempts) FROM jobs");
  CHECK(attempts == 7);
  const fs::path file = reference_workdir().parent_path() / "tiny.yaml";
  REQUIRE(grainpress("run " + file.string() + " --workdir " + reference_workdir().string()) == 0);
  CHECK(count(db, "SELECT SUM(attempts) FROM jobs") == attempts);
}

TEST_CASE("A compaction stopped by SIGTERM checkpoints - exits 75 and resumes to the same bits", "[run]") {
  // Slower rate (1.5e4 steps per compaction) so that the signal lands mid-run; its own reference.
  const fs::path dir = scratch_dir("sigterm");
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]", "[0.665, 0.68]", 900, "2.0e-5"));
  REQUIRE(grainpress("run " + file.string() + " --workdir " + (dir / "ref").string() + " --threads 1") == 0);
  const fs::path work = dir / "work";
  const pid_t pid = spawn_grainpress({"run", file.string(), "--workdir", work.string(), "--threads", "1"});
  REQUIRE(wait_for_rows(work / "results.sqlite", 40));
  kill(pid, SIGTERM);
  CHECK(wait_status(pid) == 75);
  CHECK(count(work / "results.sqlite", "SELECT COUNT(*) FROM jobs WHERE status = 'interrupted'") == 1);
  REQUIRE(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1") == 0);
  std::string why;
  CHECK(same_final_states(dir / "ref", work, &why));
  INFO(why);
  CHECK(results_of(dir / "ref" / "results.sqlite") == results_of(work / "results.sqlite"));
}

TEST_CASE("A compaction killed with SIGKILL resumes to the same bits and rows", "[run]") {
  const fs::path dir = scratch_dir("sigkill");
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]"));
  SECTION("after step 900: rows beyond the checkpoint of step 750 must be dropped") {
    const fs::path work = dir / "step";
    CHECK(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1",
                     "GRAINPRESS_TEST_KILL_AT=step:900") == -1);  // killed: no exit status
    CHECK(count(work / "results.sqlite", "SELECT MAX(step) FROM timeseries") == 900);
    CHECK(count(work / "results.sqlite", "SELECT COUNT(*) FROM jobs WHERE status = 'running'") == 1);
    resume_and_compare(file, work);
  }
  SECTION("half-way through writing a checkpoint") {
    const fs::path work = dir / "ckpt";
    CHECK(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1",
                     "GRAINPRESS_TEST_KILL_AT=checkpoint:3") == -1);
    bool tmp_left = false;
    for (const auto& e : fs::directory_iterator(work / "checkpoints")) tmp_left |= e.path().extension() == ".tmp";
    CHECK(tmp_left);
    resume_and_compare(file, work);
  }
  SECTION("at a random moment, mid-step") {
    const fs::path work = dir / "random";
    const fs::path slow = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]"), "tiny.yaml");
    const pid_t pid = spawn_grainpress({"run", slow.string(), "--workdir", work.string(), "--threads", "1"});
    REQUIRE(wait_for_rows(work / "results.sqlite", 10));
    kill(pid, SIGKILL);
    wait_status(pid);
    resume_and_compare(file, work);
  }
}

TEST_CASE("A damaged newest checkpoint is detected - an older one used - and a warning logged", "[run]") {
  const fs::path dir = scratch_dir("damaged");
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]"));
  for (const char* damage : {"truncate", "corrupt"}) {
    const fs::path work = dir / damage;
    CHECK(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1",
                     "GRAINPRESS_TEST_KILL_AT=step:1100") == -1);
    // Newest checkpoint: step 1000 (every 250 steps, 0.005 strain at 2e-5 per step).
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(work / "checkpoints"))
      if (e.path().extension() == ".h5") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    REQUIRE(files.size() >= 2);
    const fs::path newest = files.back();
    REQUIRE(newest.string().find("000000001000") != std::string::npos);
    if (std::string(damage) == "truncate") {
      fs::resize_file(newest, fs::file_size(newest) / 2);
    } else {
      std::fstream f(newest, std::ios::in | std::ios::out | std::ios::binary);
      f.seekp(std::streamoff(fs::file_size(newest) / 2));
      const std::string junk(64, '\x5a');
      f.write(junk.data(), std::streamsize(junk.size()));
    }
    resume_and_compare(file, work);
    CHECK(count(work / "results.sqlite",
                "SELECT COUNT(*) FROM events WHERE level = 'warn' AND message LIKE '%000000001000.h5 is damaged%'") ==
          1);
    // It resumed from the previous one (step 750); the rewritten step-1000 checkpoint is recorded good again.
    CHECK(count(work / "results.sqlite",
                "SELECT COUNT(*) FROM events WHERE message LIKE 'resumed from checkpoint at step 750 (fell back%'") ==
          1);
  }
}

TEST_CASE("An exploding compaction fails within a few steps naming the timestep - its last good checkpoint untouched",
          "[run]") {
  const fs::path dir = scratch_dir("explode");
  std::string text = tiny_campaign_text("[1.0]");
  const std::string dt = "dt: 0.1";
  text.replace(text.find(dt), dt.size(), "dt: 1.0");  // the largest the schema allows, ~4x beyond Verlet's limit here
  const fs::path file = write_campaign(dir, text);
  const fs::path work = dir / "w";
  const fs::path db = work / "results.sqlite";
  CHECK(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1") == 1);
  CHECK(count(db,
              "SELECT COUNT(*) FROM jobs WHERE kind = 'compact' AND status = 'failed' AND "
              "error LIKE 'unstable at step %likely cause: timestep too large%'") == 1);
  // Detected within a few steps: the unstable mode grows ~(omega dt)^2 ~ 20x per step.
  gp::store::Store s = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
  const std::string err = s.query("SELECT error FROM jobs WHERE kind = 'compact'").rows.at(0).at(0).value;
  INFO(err);
  const long long step = std::stoll(err.substr(std::string("unstable at step ").size()));
  CHECK(step >= 1);
  CHECK(step <= 10);
  // Nothing of the unstable steps is stored: the step-0 row and checkpoint
  // only, and that checkpoint still reads back.
  CHECK(count(db, "SELECT COUNT(*) FROM timeseries WHERE step > 0") == 0);
  CHECK(count(db, "SELECT COUNT(*) FROM checkpoints WHERE step > 0") == 0);
  const std::string id = s.query("SELECT id FROM jobs WHERE kind = 'compact'").rows.at(0).at(0).value;
  const auto latest = gp::checkpoint::CheckpointSet(work / "checkpoints", id).latest_good();
  REQUIRE(latest.found());
  CHECK(latest.checkpoint->system.step == 0);
  CHECK(latest.rejected.empty());
}

TEST_CASE("A sweep of what is measured measures the one compaction every way it asks", "[run]") {
  const fs::path dir = scratch_dir("measure_sweep");
  std::string text = tiny_campaign_text("[1.0]");
  text.replace(text.find("  seeds: [3]\n"), 13,
               "  seeds: [3]\n  combine: one_at_a_time\n  parameters:\n    measure.phi.points: [1.0e5]\n"
               "    measure.targets: [[0.67]]\n");
  const fs::path file = write_campaign(dir, text);
  const fs::path db = dir / "w" / "results.sqlite";
  REQUIRE(grainpress("run " + file.string() + " --workdir " + (dir / "w").string() + " --threads 1") == 0);
  CHECK(count(db, "SELECT COUNT(*) FROM jobs WHERE status <> 'done'") == 0);
  CHECK(count(db, "SELECT COUNT(*) FROM jobs WHERE kind = 'compact'") == 1);
  // The base: rows keyed by the compaction, 2e4 points.
  CHECK(count(db,
              "SELECT COUNT(*) FROM measurements m JOIN jobs j ON j.id = m.job_id "
              "WHERE j.kind = 'compact' AND m.phi_points = 20000") == 2);
  // The other variants: keyed by their measurement jobs, 1e5 points at the
  // base targets, and the third variant's own target 0.67.
  CHECK(count(db,
              "SELECT COUNT(*) FROM measurements m JOIN jobs j ON j.id = m.job_id "
              "WHERE j.kind = 'measure' AND m.phi_points = 100000") == 2);
  CHECK(count(db,
              "SELECT COUNT(*) FROM measurements m JOIN jobs j ON j.id = m.job_id "
              "WHERE j.kind = 'measure' AND m.target_phi = 0.67 AND m.phi_points = 20000") == 1);
}

TEST_CASE(
    "A for_strain segment after an until_phi one lasts its strain from the crossing row - and resumes to the same bits",
    "[run]") {
  // The tiny cube: 2e-4 until the tracked phi reaches 0.665 (a row near step
  // 400), then 1e-4 for a per-edge strain of 0.006 (600 steps), then 2e-4 to
  // the volumetric stop. The segment is longer than every_strain (0.005), so
  // one strain checkpoint falls inside it.
  const fs::path dir = scratch_dir("for_strain");
  std::string text = tiny_campaign_text("[1.0]", "[0.68]");
  const std::string seg = "    - {rate: 2.0e-4}\n";
  text.replace(text.find(seg), seg.size(),
               "    - {rate: 2.0e-4, until_phi: 0.665}\n    - {rate: 1.0e-4, for_strain: 0.006}\n"
               "    - {rate: 2.0e-4}\n");
  const fs::path file = write_campaign(dir, text);
  const fs::path ref = dir / "ref";
  REQUIRE(grainpress("run " + file.string() + " --workdir " + ref.string() + " --threads 1") == 0);
  gp::store::Store db = gp::store::Store::open((ref / "results.sqlite").string(), gp::store::OpenMode::read_only);
  const std::string id = db.query("SELECT id FROM jobs WHERE kind = 'compact'").rows.at(0).at(0).value;
  // The crossing row: judged on the phi of near_threshold_points points (its event), not the row's tracked phi.
  const auto ended = db.query("SELECT message FROM events WHERE message LIKE 'schedule segment 0 ends at step %'").rows;
  REQUIRE(ended.size() == 1);
  const std::string msg = ended[0][0].value;
  const std::string at = msg.substr(std::string("schedule segment 0 ends at step ").size());
  const auto crossing = db.query("SELECT step, strain FROM timeseries WHERE step = " + at.substr(0, at.find(':'))).rows;
  REQUIRE(crossing.size() == 1);
  CHECK(msg.find("from " + std::to_string(gp::run::near_threshold_points) + " points") != std::string::npos);
  const std::int64_t step_c = std::stoll(crossing[0][0].value);
  const double strain_c = std::stod(crossing[0][1].value);  // shortest round-trip text: the row's strain to the bit

  // The resolved schedule, as checkpointed: the crossing row's strain, then that plus 0.006.
  const auto final_ckpt = gp::checkpoint::CheckpointSet(ref / "checkpoints", id).latest_good();
  REQUIRE(final_ckpt.found());
  const auto& segs = final_ckpt.checkpoint->extra.deformation.compaction.segments();
  REQUIRE(segs.size() == 3);
  CHECK(segs[0].rate == 2e-4);
  CHECK(segs[0].until_strain == strain_c);
  CHECK(segs[1].rate == 1e-4);
  CHECK(segs[1].until_strain == strain_c + 0.006);
  CHECK(std::isinf(segs[2].until_strain));
  // The rows see the rate change: strain per row (50 steps of dt 0.1) is
  // 1e-3 before the crossing, 5e-4 after it. Tolerance: strains of ~0.01
  // computed from the elapsed time carry a few 1e-18 of round-off, ~1e-14 of
  // the difference.
  const auto per_row = [&](std::int64_t step) {
    const auto r = db.query("SELECT strain FROM timeseries WHERE step IN (" + std::to_string(step) + ", " +
                            std::to_string(step + 50) + ") ORDER BY step")
                       .rows;
    REQUIRE(r.size() == 2);
    return std::stod(r[1][0].value) - std::stod(r[0][0].value);
  };
  CHECK(per_row(step_c - 50) == Approx(1e-3).epsilon(1e-12));
  CHECK(per_row(step_c) == Approx(5e-4).epsilon(1e-12));
  CHECK(per_row(step_c + 500) == Approx(5e-4).epsilon(1e-12));

  // Killed 560 steps into the segment (strain 0.0056 of its 0.006): the
  // strain checkpoint at the first multiple of 0.005 past the crossing lies
  // inside the segment, with the schedule resolved; the resume starts there.
  const fs::path work = dir / "killed";
  const std::int64_t kill = step_c + 560;
  CHECK(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1",
                   "GRAINPRESS_TEST_KILL_AT=step:" + std::to_string(kill)) == -1);
  {
    const auto latest = gp::checkpoint::CheckpointSet(work / "checkpoints", id).latest_good();
    REQUIRE(latest.found());
    const auto& c = *latest.checkpoint;
    INFO("checkpoint at step " << c.system.step << ", crossing at " << step_c);
    REQUIRE(c.system.step > step_c);
    REQUIRE(c.system.step < kill);
    CHECK(c.extra.values.at("phi_segment") == -1);  // nothing left to resolve
    const auto& s = c.extra.deformation.compaction.segments();
    REQUIRE(s.size() == 3);
    CHECK(s[1].until_strain == strain_c + 0.006);
  }
  REQUIRE(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1") == 0);
  std::string why;
  CHECK(same_final_states(ref, work, &why));
  INFO(why);
  CHECK(results_of(ref / "results.sqlite") == results_of(work / "results.sqlite"));
}
