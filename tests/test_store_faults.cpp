// Issue 25: what a run does when its database is lost, when its campaign
// was edited, and when two runs meet. Each case ends either in the rows of an
// uninterrupted run or in a refusal that names what is wrong.
#include <catch2/catch.hpp>

#include <sys/stat.h>

#include <set>

#include "campaign/checkpoint/checkpoint.hpp"
#include "campaign/store/run_lock.hpp"
#include "campaign_fixture.hpp"

using namespace gp_test;

namespace {

struct Outcome {
  int rc = 0;
  std::string output;  // stdout and stderr
};

// Runs grainpress like gp_test::grainpress, keeping what it printed.
Outcome grainpress_output(const std::string& args, const std::string& env = "") {
  static int n = 0;
  static const fs::path logs = scratch_dir("logs");
  const fs::path log = logs / ("log" + std::to_string(++n) + ".txt");
  const std::string cmd =
      env + (env.empty() ? "" : " ") + std::string(GP_BINARY) + " " + args + " >" + log.string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  Outcome o;
  o.rc = !WIFEXITED(rc) ? -1 : WEXITSTATUS(rc) == 128 + SIGKILL ? -1 : WEXITSTATUS(rc);
  std::ifstream in(log);
  std::ostringstream s;
  s << in.rdbuf();
  o.output = s.str();
  return o;
}

std::string run_args(const fs::path& file, const fs::path& work, const std::string& more = "") {
  return "run " + file.string() + " --workdir " + work.string() + " --threads 1" + (more.empty() ? "" : " " + more);
}

// The uninterrupted tiny campaign (eps_p 1.0 and 0.02), run once per process.
const fs::path& reference() {
  static const fs::path w = [] {
    const fs::path dir = scratch_dir("faults_reference");
    const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]"));
    REQUIRE(grainpress(run_args(file, dir / "work")) == 0);
    return dir / "work";
  }();
  return w;
}

// Compaction ids in the order the reference ran them.
std::vector<std::string> compactions_in_order() {
  gp::store::Store s =
      gp::store::Store::open((reference() / "results.sqlite").string(), gp::store::OpenMode::read_only);
  std::vector<std::string> ids;
  for (const auto& r : s.query("SELECT id FROM jobs WHERE kind = 'compact' ORDER BY started").rows)
    ids.push_back(r[0].value);
  return ids;
}

std::string view_of(const fs::path& db, const std::string& view) {
  gp::store::Store s = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
  return gp::cli::to_csv(s.query("SELECT * FROM " + view + " ORDER BY 2, 5"));
}

std::set<std::string> column_set(const fs::path& db, const std::string& sql) {
  gp::store::Store s = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
  std::set<std::string> out;
  for (const auto& r : s.query(sql).rows) out.insert(r[0].value);
  return out;
}

void remove_database(const fs::path& db) {
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(db.string() + suffix);
}

}  // namespace

// ---------------------------------------------------------------- item 4

TEST_CASE(
    "A rerun after the database was lost refuses naming the jobs and rows missing - --recompute-lost gives the rows of "
    "an uninterrupted run",
    "[run][faults]") {
  const fs::path dir = scratch_dir("lost_between");
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]"));
  const std::string first = compactions_in_order().at(0);
  for (const char* how : {"deleted", "emptied"}) {
    DYNAMIC_SECTION("database " << how) {
      const fs::path work = dir / how;
      const fs::path db = work / "results.sqlite";
      // killed at step 900 of the first compaction: its checkpoints reach step 750
      REQUIRE(grainpress(run_args(file, work), "GRAINPRESS_TEST_KILL_AT=step:900") == -1);
      remove_database(db);
      if (std::string(how) == "emptied") std::ofstream(db).flush();  // an empty file where the database was
      const Outcome o = grainpress_output(run_args(file, work));
      CHECK(o.rc == 2);
      INFO(o.output);
      CHECK(o.output.find("lacks the time series") != std::string::npos);
      CHECK(o.output.find(db.string()) != std::string::npos);
      CHECK(o.output.find(first + " (eps_p 1, seed 3): checkpoint at step 750, 0 of its 16 rows") != std::string::npos);
      CHECK(o.output.find("--recompute-lost") != std::string::npos);
      CHECK(count(db, "SELECT COUNT(*) FROM timeseries") == 0);  // nothing ran
      REQUIRE(grainpress(run_args(file, work, "--recompute-lost")) == 0);
      CHECK(results_of(reference() / "results.sqlite") == results_of(db));
      std::string why;
      CHECK(same_final_states(reference(), work, &why));
      INFO(why);
      // and from then on an ordinary rerun has nothing to complain about
      CHECK(grainpress(run_args(file, work)) == 0);
    }
  }
}

TEST_CASE("A database replaced by an older copy is refused like a lost one", "[run][faults]") {
  const fs::path dir = scratch_dir("lost_older");
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]"));
  const fs::path work = dir / "work";
  const fs::path db = work / "results.sqlite";
  // a copy taken when the first compaction was killed at step 300 (rows to 300, checkpoints to 250)
  REQUIRE(grainpress(run_args(file, work), "GRAINPRESS_TEST_KILL_AT=step:300") == -1);
  { gp::store::Store s = gp::store::Store::open(db.string()); }  // closing folds the WAL in: the copy is whole
  fs::copy_file(db, dir / "old.sqlite");
  REQUIRE(grainpress(run_args(file, work), "GRAINPRESS_TEST_KILL_AT=step:900") == -1);
  remove_database(db);
  fs::copy_file(dir / "old.sqlite", db);
  const Outcome o = grainpress_output(run_args(file, work));
  CHECK(o.rc == 2);
  INFO(o.output);
  CHECK(o.output.find("checkpoint at step 750, 7 of its 16 rows") != std::string::npos);
}

TEST_CASE("A database deleted during a run stops it with an error - its checkpoints intact", "[run][faults]") {
  const fs::path dir = scratch_dir("lost_during");
  // 1.5e4 steps per compaction: the deletion lands mid-run
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]", "[0.665, 0.68]", 900, "2.0e-5"));
  const fs::path work = dir / "work";
  const pid_t pid = spawn_grainpress({"run", file.string(), "--workdir", work.string(), "--threads", "1"});
  REQUIRE(wait_for_rows(work / "results.sqlite", 10));
  fs::remove(work / "results.sqlite");  // the -wal stays, as after a careless rm
  CHECK(wait_status(pid) == 2);
  std::size_t readable = 0;
  for (const auto& e : fs::directory_iterator(work / "checkpoints")) {
    if (e.path().extension() != ".h5") continue;
    CHECK_NOTHROW(gp::checkpoint::read_checkpoint(e.path()));
    ++readable;
  }
  CHECK(readable >= 1);
}

TEST_CASE("After a SIGKILL the .sqlite file alone holds the rows of every job finished before the kill",
          "[run][faults]") {
  const fs::path dir = scratch_dir("wal");
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]"));
  const fs::path work = dir / "work";
  const std::string second = compactions_in_order().at(1);
  REQUIRE(grainpress(run_args(file, work), "GRAINPRESS_TEST_KILL_AT=step:900@" + second) == -1);
  const fs::path alone = dir / "alone.sqlite";  // the main file without its -wal
  fs::copy_file(work / "results.sqlite", alone);
  const fs::path ref = reference() / "results.sqlite";
  const std::set<std::string> finished = column_set(alone, "SELECT id FROM jobs WHERE status = 'done' ORDER BY id");
  // the build, the first compaction and its two measurements
  CHECK(finished.size() == 4);
  for (const std::string& id : finished) {
    INFO(id);
    CHECK(count(alone, "SELECT COUNT(*) FROM timeseries WHERE job_id = '" + id + "'") ==
          count(ref, "SELECT COUNT(*) FROM timeseries WHERE job_id = '" + id + "'"));
    CHECK(count(alone, "SELECT COUNT(*) FROM measurements WHERE job_id = '" + id + "'") ==
          count(ref, "SELECT COUNT(*) FROM measurements WHERE job_id = '" + id + "'"));
  }
}

TEST_CASE("A write to a database file deleted - replaced or emptied under its connection throws naming the file",
          "[store][faults]") {
  const fs::path dir = scratch_dir("store_lost");
  for (const char* how : {"deleted", "replaced", "emptied"}) {
    const fs::path db = dir / (std::string(how) + ".sqlite");
    gp::store::Store s = gp::store::Store::open(db.string());
    s.log_event(gp::store::Level::info, "before");
    { gp::store::Store other = gp::store::Store::open((dir / "other.sqlite").string()); }
    if (std::string(how) == "deleted") fs::remove(db);
    else if (std::string(how) == "replaced") fs::rename(dir / "other.sqlite", db);
    else fs::resize_file(db, 0);
    INFO(how);
    CHECK_THROWS_WITH(s.log_event(gp::store::Level::info, "after"),
                      Catch::Contains(db.string()) &&
                          Catch::Contains(std::string("was ") + (std::string(how) == "deleted"    ? "deleted"
                                                                 : std::string(how) == "replaced" ? "replaced"
                                                                                                  : "emptied")));
  }
}

// ---------------------------------------------------------------- item 5

TEST_CASE(
    "Rerunning an edited campaign refuses naming the jobs it would orphan - --replace-plan shows only the new plan",
    "[run][faults]") {
  const fs::path dir = scratch_dir("edit");
  const fs::path work = dir / "work";
  const fs::path db = work / "results.sqlite";
  const fs::path old_file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]"));
  // killed mid-way: the first compaction stays 'running'
  REQUIRE(grainpress(run_args(old_file, work), "GRAINPRESS_TEST_KILL_AT=step:900") == -1);
  const std::set<std::string> old_ids = column_set(db, "SELECT id FROM jobs");
  REQUIRE(old_ids.size() == 7);

  // the edit: another final rate
  const std::string edited = tiny_campaign_text("[1.0, 0.02]", "[0.665, 0.68]", 900, "3.0e-4");
  const fs::path file = write_campaign(dir, edited);
  const Outcome refused = grainpress_output(run_args(file, work));
  CHECK(refused.rc == 2);
  INFO(refused.output);
  // the scene is unchanged: the build job is in both plans, the other six are orphans
  const std::string build = *column_set(db, "SELECT id FROM jobs WHERE kind = 'build'").begin();
  CHECK(refused.output.find("planned differently: 6 of its jobs") != std::string::npos);
  for (const std::string& id : old_ids)
    if (id != build) CHECK(refused.output.find(id) != std::string::npos);
  CHECK(refused.output.find("rate=0.00020000000000000001") != std::string::npos);  // what differs, both ways
  CHECK(refused.output.find("rate=0.00029999999999999997") != std::string::npos);
  CHECK(refused.output.find("--replace-plan") != std::string::npos);
  CHECK(count(db, "SELECT COUNT(*) FROM jobs") == 7);  // the refusal changed nothing

  // its uninterrupted reference, in a fresh database
  const fs::path fresh = dir / "fresh";
  REQUIRE(grainpress(run_args(file, fresh)) == 0);

  REQUIRE(grainpress(run_args(file, work, "--replace-plan")) == 0);
  for (const char* view : {"pressure_vs_phi", "moduli_vs_phi", "frac_plastic_vs_phi", "bulk_pressure_vs_strain"}) {
    INFO(view);
    CHECK(view_of(db, view) == view_of(fresh / "results.sqlite", view));
  }
  CHECK(count(db, "SELECT COUNT(DISTINCT job_id) FROM pressure_vs_phi WHERE eps_p = 1") == 1);
  CHECK(count(db, "SELECT COUNT(*) FROM jobs WHERE status = 'running'") == 0);
  const Outcome status = grainpress_output("status --db " + db.string());
  CHECK(status.rc == 0);
  const Outcome json = grainpress_output("status --json --db " + db.string());
  CHECK(json.rc == 0);
  for (const std::string& id : old_ids) {
    INFO(id);
    CHECK((status.output.find(id) != std::string::npos) == (id == build));
    CHECK((json.output.find(id) != std::string::npos) == (id == build));
  }

  // adding jobs is no conflict: another eps_p runs beside the current ones
  const fs::path more = write_campaign(dir, tiny_campaign_text("[1.0, 0.02, 0.5]", "[0.665, 0.68]", 900, "3.0e-4"));
  CHECK(grainpress(run_args(more, work)) == 0);
}

TEST_CASE("A target taken out of the list retires its measurements - the views show only the targets planned",
          "[run][faults]") {
  const fs::path dir = scratch_dir("edit_targets");
  const fs::path work = dir / "work";
  const fs::path db = work / "results.sqlite";
  REQUIRE(grainpress(run_args(write_campaign(dir, tiny_campaign_text("[1.0, 0.02]")), work)) == 0);
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]", "[0.665]"));
  const Outcome refused = grainpress_output(run_args(file, work));
  CHECK(refused.rc == 2);
  INFO(refused.output);
  CHECK(refused.output.find("planned differently: 2 of its jobs") != std::string::npos);
  CHECK(refused.output.find("phi_target=0.68000000000000005") != std::string::npos);
  REQUIRE(grainpress(run_args(file, work, "--replace-plan")) == 0);
  const fs::path fresh = dir / "fresh";
  REQUIRE(grainpress(run_args(file, fresh)) == 0);
  CHECK(count(db, "SELECT COUNT(*) FROM moduli_vs_phi WHERE target_phi = 0.68") == 0);
  CHECK(view_of(db, "moduli_vs_phi") == view_of(fresh / "results.sqlite", "moduli_vs_phi"));
  CHECK(view_of(db, "pressure_vs_phi") == view_of(fresh / "results.sqlite", "pressure_vs_phi"));
}

// ---------------------------------------------------------------- item 6

TEST_CASE(
    "A second run on the same database or work directory refuses at once naming the first - a killed run leaves no "
    "lock",
    "[run][faults]") {
  const fs::path dir = scratch_dir("lock");
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]", "[0.665, 0.68]", 900, "2.0e-5"));
  const fs::path work = dir / "work";
  const fs::path db = work / "results.sqlite";
  const pid_t pid = spawn_grainpress({"run", file.string(), "--workdir", work.string(), "--threads", "1"});
  REQUIRE(wait_for_rows(db, 5));
  const std::string holder = "is being run by pid " + std::to_string(pid) + " on host ";
  const auto t0 = std::chrono::steady_clock::now();
  SECTION("same work directory and database") {
    const Outcome o = grainpress_output(run_args(file, work));
    CHECK(o.rc == 2);
    INFO(o.output);
    CHECK(o.output.find("the work directory " + work.string() + " " + holder) != std::string::npos);
  }
  SECTION("same database, another work directory") {
    const Outcome o = grainpress_output(run_args(file, dir / "other", "--db " + db.string()));
    CHECK(o.rc == 2);
    INFO(o.output);
    CHECK(o.output.find("the results database " + db.string() + " " + holder) != std::string::npos);
  }
  SECTION("the same database through a symbolic link") {
    fs::create_symlink(db, dir / "link.sqlite");
    const Outcome o = grainpress_output(run_args(file, dir / "other", "--db " + (dir / "link.sqlite").string()));
    CHECK(o.rc == 2);
    INFO(o.output);
    CHECK(o.output.find(holder) != std::string::npos);
  }
  SECTION("same work directory, another database") {
    const Outcome o = grainpress_output(run_args(file, work, "--db " + (dir / "other.sqlite").string()));
    CHECK(o.rc == 2);
    INFO(o.output);
    CHECK(o.output.find("the work directory " + work.string() + " " + holder) != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "other.sqlite"));  // refused before anything was created
  }
  // at once: without waiting for the first run (whose jobs take seconds)
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5));
  // reading needs no lock
  CHECK(grainpress("status --db " + db.string()) == 0);
  CHECK(grainpress("query --db " + db.string() + " \"SELECT COUNT(*) FROM jobs\"") == 0);
  kill(pid, SIGKILL);
  wait_status(pid);
  // the kernel released the killed run's lock: the next run resumes and finishes
  CHECK(grainpress(run_args(file, work)) == 0);
}

TEST_CASE("A run lock is refused to a second holder with the first one's pid - and free again once released",
          "[store][faults]") {
  const fs::path dir = scratch_dir("lock_unit");
  const std::string f = (dir / "x.lock").string();
  {
    gp::store::RunLock a(f, "the thing");
    // flock locks belong to open file descriptions: a second open in the same process conflicts too
    CHECK_THROWS_WITH(gp::store::RunLock(f, "the thing"),
                      Catch::Contains("the thing is being run by pid " + std::to_string(getpid())) &&
                          Catch::Contains("lock file " + f));
  }
  CHECK_NOTHROW(gp::store::RunLock(f, "the thing"));
}
