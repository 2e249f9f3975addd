// Issue 23: the results database is the index of the files a run wrote (the
// artifacts table, schemas/results.sql) and names the build of every job
// (jobs.program_version), so tools/plot and `grainpress export` find the
// files wherever the database is.
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "campaign/run/mpi_link.hpp"
#include "campaign/store/results_schema.hpp"
#include "campaign/store/store.hpp"
#include "campaign_fixture.hpp"
#include "core/version.hpp"

using namespace gp_test;
using gp::store::ArtifactKind;
using gp::store::ArtifactRow;

namespace {

// FNV-1a 64 written out again here, byte by byte, so the test does not
// check file_checksum against itself.
std::string fnv1a64_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  unsigned long long h = 14695981039346656037ull;
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ull;
  char hex[32];
  std::snprintf(hex, sizeof hex, "fnv1a64:%016llx", h);
  return hex;
}

std::string output_of(const std::string& cmd) {
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  pclose(p);
  return out;
}

// Every regular file below `dir` but the run lock and the database's own
// (results.sqlite, its -wal, -shm and .lock), absolute.
std::set<std::string> files_below(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != "run.lock" &&
        e.path().filename().string().rfind("results.sqlite", 0) != 0)
      out.insert(fs::weakly_canonical(e.path()).string());
  return out;
}

std::vector<ArtifactRow> artifacts_of(const fs::path& db) {
  gp::store::Store s = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
  return s.artifacts();
}

// Each recorded file exists with the recorded size and checksum.
void require_recorded_files_intact(const fs::path& db) {
  gp::store::Store s = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
  for (const ArtifactRow& a : s.artifacts()) {
    const fs::path p = s.resolve_artifact(a.path);
    INFO(a.path);
    REQUIRE(fs::is_regular_file(p));
    CHECK(std::int64_t(fs::file_size(p)) == a.size);
    CHECK(fnv1a64_of(p) == a.checksum);
    CHECK(a.program_version == gp::version_string());
  }
}

}  // namespace

TEST_CASE("A run whose database is outside its work directory records every file it keeps - with size and checksum",
          "[run][store]") {
  const fs::path dir = scratch_dir("artifacts_outside");
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]"));
  const fs::path work = dir / "work", db = dir / "elsewhere" / "r.sqlite";
  fs::create_directories(db.parent_path());
  REQUIRE(grainpress("run " + file.string() + " --workdir " + work.string() + " --db " + db.string() +
                     " --threads 1") == 0);

  const std::vector<ArtifactRow> arts = artifacts_of(db);
  // The recorded files are exactly the files the run left in its work
  // directory: pruned checkpoints are gone from both.
  std::set<std::string> recorded;
  std::map<ArtifactKind, int> per_kind;
  for (const ArtifactRow& a : arts) {
    CHECK(fs::path(a.path).is_absolute());  // not below the database's directory
    recorded.insert(a.path);
    per_kind[a.kind]++;
  }
  CHECK(recorded.size() == arts.size());
  CHECK(recorded == files_below(work));
  CHECK(per_kind[ArtifactKind::scene] == 1);
  CHECK(per_kind[ArtifactKind::checkpoint] == 2 * 3);  // two compactions, checkpoint.keep = 3
  CHECK(per_kind[ArtifactKind::target] == 2 * 2);      // two compactions x two targets
  CHECK(per_kind[ArtifactKind::snapshot] == 2 * 2);
  CHECK(per_kind[ArtifactKind::branch] == 1);  // eps_p 0.02 branches off the elastic trunk
  CHECK(per_kind[ArtifactKind::ladder] >= 1);
  // More checkpoints were written than kept, so pruning did remove rows.
  CHECK(count(db, "SELECT COUNT(*) FROM checkpoints c JOIN jobs j ON j.id = c.job_id WHERE j.kind = 'compact'") > 6);
  require_recorded_files_intact(db);
  for (const ArtifactRow& a : arts)
    if (a.kind == ArtifactKind::target || a.kind == ArtifactKind::snapshot) CHECK(std::isfinite(a.target_phi));

  // Every job row names the build that ran it; status --json shows it.
  CHECK(count(db, "SELECT COUNT(*) FROM jobs") == 7);
  gp::store::Store s = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
  const auto versions = s.query("SELECT DISTINCT program_version FROM jobs");
  REQUIRE(versions.rows.size() == 1);
  CHECK(versions.rows[0][0].value == gp::version_string());
  const std::string status = output_of(std::string(GP_BINARY) + " status --json --db " + db.string());
  const std::string field = "\"program_version\": \"" + gp::version_string() + "\"";
  std::size_t seen = 0;
  for (std::size_t at = status.find(field); at != std::string::npos; at = status.find(field, at + 1)) ++seen;
  CHECK(seen == 7);

  // export finds a target state and the newest checkpoint through the table
  // (the database's own directory holds none of them).
  const std::string trunk =
      s.query("SELECT id FROM jobs WHERE kind = 'compact' AND eps_p = 1.0").rows.at(0).at(0).value;
  const fs::path target = work / "targets" / (trunk + ".phi0.68.h5");
  const std::string ex = output_of(std::string(GP_BINARY) + " export --job " + trunk + " --target 0.68 --db " +
                                   db.string() + " --out " + (dir / "t.dump").string());
  INFO(ex);
  CHECK(ex.find("from " + target.string()) != std::string::npos);
  CHECK(fs::is_regular_file(dir / "t.dump"));
  const std::string newest = s.query("SELECT path FROM artifacts WHERE kind = 'checkpoint' AND job_id = '" + trunk +
                                     "' ORDER BY step DESC LIMIT 1")
                                 .rows.at(0)
                                 .at(0)
                                 .value;
  const std::string ec = output_of(std::string(GP_BINARY) + " export --job " + trunk + " --db " + db.string() +
                                   " --out " + (dir / "c.dump").string());
  INFO(ec);
  CHECK(ec.find("from " + newest) != std::string::npos);

  // tools/plot's lookup finds the snapshots, and Fig. 2 is drawn from them.
  const std::string tools = std::string(GP_TEST_DIR) + "/../tools";
  const std::string py = "/usr/bin/python3";
  if (fs::exists(py)) {
    const std::string found =
        output_of("PYTHONPATH=" + tools + " " + py +
                  " -c \"from grainpress_analysis import queries as q; import sys; "
                  "c = q.connect(sys.argv[1]); print(sorted(p for e, t, p in q.snapshot_paths(c, sys.argv[1])))\" " +
                  db.string());
    for (const ArtifactRow& a : arts)
      if (a.kind == ArtifactKind::snapshot) CHECK(found.find("'" + a.path + "'") != std::string::npos);
    const std::string plot =
        output_of(py + " " + tools + "/plot " + db.string() + " " + (dir / "figs").string() + " --only fig02 --dpi 40");
    INFO(plot);
    CHECK(fs::is_regular_file(dir / "figs" / "fig02_packing.png"));
  }
}

TEST_CASE("A database inside its work directory records relative paths - moved with it - export still finds the files",
          "[run][store]") {
  const fs::path dir = scratch_dir("artifacts_inside");
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0]"));
  REQUIRE(grainpress("run " + file.string() + " --workdir " + (dir / "work").string() + " --threads 1") == 0);
  fs::rename(dir / "work", dir / "moved");
  const fs::path db = dir / "moved" / "results.sqlite";
  const std::vector<ArtifactRow> arts = artifacts_of(db);
  REQUIRE(!arts.empty());
  for (const ArtifactRow& a : arts) CHECK(fs::path(a.path).is_relative());
  require_recorded_files_intact(db);
  std::string id;  // the compaction
  for (const ArtifactRow& a : arts)
    if (a.kind == ArtifactKind::target) id = a.job_id;
  REQUIRE(!id.empty());
  const std::string ex = output_of(std::string(GP_BINARY) + " export --job " + id + " --target 0.665 --db " +
                                   db.string() + " --out " + (dir / "t.data").string());
  INFO(ex);
  CHECK(ex.find("from " + (dir / "moved" / "targets").string()) != std::string::npos);
}

TEST_CASE("A run killed mid-way and resumed leaves the index equal to the files it keeps", "[run][resume][store]") {
  const fs::path dir = scratch_dir("artifacts_resume");
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0]"));
  const fs::path work = dir / "work";
  const std::string run = "run " + file.string() + " --workdir " + work.string() + " --threads 1";
  REQUIRE(grainpress(run, "GRAINPRESS_TEST_KILL_AT=step:900") == -1);  // killed: no exit status
  REQUIRE(grainpress(run) == 0);
  std::set<std::string> recorded;
  for (const ArtifactRow& a : artifacts_of(work / "results.sqlite"))
    recorded.insert(fs::weakly_canonical(work / a.path).string());
  CHECK(recorded == files_below(work));
  require_recorded_files_intact(work / "results.sqlite");
}

TEST_CASE("The artifact sink calls cross the MPI encoding unchanged - the path stored relative to the database",
          "[store][mpi]") {
  const fs::path dir = scratch_dir("artifacts_encoding");
  const fs::path f = dir / "snapshots" / "x.dump";
  fs::create_directories(f.parent_path());
  std::ofstream(f) << "ITEM: TIMESTEP\n7\n";
  gp::store::Store s = gp::store::Store::open((dir / "r.sqlite").string());
  gp::run::LocalSink local(s);
  const ArtifactRow a = gp::store::describe_artifact(ArtifactKind::snapshot, "job1", f, 0.655, 7);
  gp::run::apply_sink_call(gp::run::encode_insert_artifact(a), local);
  auto back = s.artifacts();
  REQUIRE(back.size() == 1);
  CHECK(back[0].kind == ArtifactKind::snapshot);
  CHECK(back[0].job_id == "job1");
  CHECK(back[0].target_phi == 0.655);  // exact: the double's bytes travel
  CHECK(back[0].step == 7);
  CHECK(back[0].path == "snapshots/x.dump");
  CHECK(back[0].size == 17);
  CHECK(back[0].checksum == fnv1a64_of(f));
  gp::run::apply_sink_call(gp::run::encode_remove_artifact(fs::absolute(f).string()), local);
  CHECK(s.artifacts().empty());
}

TEST_CASE("Under mpirun the workers' files are recorded as in a one-rank run", "[mpi]") {
  const fs::path dir = scratch_dir("artifacts_mpi");
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]"));
  REQUIRE(grainpress("run " + file.string() + " --workdir " + (dir / "one").string() + " --threads 1") == 0);
  const std::string mpirun =
      "ASAN_OPTIONS=detect_leaks=0 mpirun --allow-run-as-root --oversubscribe -x ASAN_OPTIONS -np 2 ";
  REQUIRE(std::system((mpirun + GP_BINARY + " run " + file.string() + " --workdir " + (dir / "two").string() + " >" +
                       (dir / "mpi.log").string() + " 2>&1")
                          .c_str()) == 0);
  const fs::path db = dir / "two" / "results.sqlite";
  CHECK(count(db, "SELECT COUNT(*) FROM jobs WHERE rank = 1 AND program_version IS NOT NULL") == 7);
  // The same files (paths relative to each database), recorded by rank 0 from rank 1's calls.
  auto listing = [](const fs::path& d) {
    std::set<std::tuple<std::string, std::string, std::string, std::int64_t>> out;
    for (const ArtifactRow& a : artifacts_of(d))
      out.insert({std::string(gp::store::to_string(a.kind)), a.job_id, a.path, a.step.value_or(-1)});
    return out;
  };
  CHECK(listing(dir / "one" / "results.sqlite") == listing(db));
  require_recorded_files_intact(db);
}

TEST_CASE("A schema-2 database gains jobs.program_version and the artifacts table when opened read-write", "[store]") {
  const fs::path dir = scratch_dir("artifacts_v2");
  const fs::path db = dir / "v2.sqlite";
  {
    // Today's schema without what versions 4 and 3 added.
    std::string v2(gp::store::results_schema_sql());
    const std::size_t s4 = v2.find(",\n  -- Schema 4, last");
    REQUIRE(s4 != std::string::npos);
    v2.erase(s4, v2.find("\n);", s4) - s4);
    const std::size_t from = v2.find("\n  -- Schema 3, last");
    const std::size_t to = v2.find("  program_version TEXT\n);");
    REQUIRE(from != std::string::npos);
    REQUIRE(to > from);
    REQUIRE(v2[from - 1] == ',');  // after jobs.created
    v2.erase(from - 1, to + std::string("  program_version TEXT").size() - (from - 1));
    const std::size_t t0 = v2.find("CREATE TABLE IF NOT EXISTS artifacts");
    const std::size_t t1 = v2.find("-- What happened, for people");
    REQUIRE(t0 != std::string::npos);
    REQUIRE(t1 > t0);
    v2.erase(t0, t1 - t0);
    v2.replace(v2.find("PRAGMA user_version = 5"), 23, "PRAGMA user_version = 2");
    gp::store::Database d(db.string());
    d.exec(v2);
    d.exec(
        "INSERT INTO campaigns (id, name, file, spec) VALUES (1, 'c', 'c.yaml', 'spec');"
        "INSERT INTO jobs (id, campaign_id, kind, params) VALUES ('j', 1, 'compact', '{}');"
        "INSERT INTO campaign_jobs VALUES (1, 'j');");
  }
  {
    gp::store::Store ro = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
    CHECK(!ro.has_column("jobs", "program_version"));
    CHECK(ro.artifacts().empty());
  }
  const std::string status = output_of(std::string(GP_BINARY) + " status --json --db " + db.string());
  CHECK(status.find("\"program_version\": null") != std::string::npos);
  gp::store::Store s = gp::store::Store::open(db.string());
  CHECK(s.has_column("jobs", "program_version"));
  CHECK(s.has_column("artifacts", "checksum"));
  CHECK(s.query("PRAGMA user_version").rows.at(0).at(0).value == "5");  // the version of schemas/results.sql
  s.start_job("j", "host", 0);
  CHECK(s.query("SELECT program_version FROM jobs WHERE id = 'j'").rows.at(0).at(0).value == gp::version_string());
}
