// The results store: transactions, WAL, job identity, the time series
// protocol and the views that give the paper's curves.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "campaign/cli/format.hpp"
#include "campaign/store/database.hpp"
#include "campaign/store/results_schema.hpp"
#include "campaign/store/store.hpp"

using namespace gp::store;
namespace fs = std::filesystem;

namespace {

// Every scratch file of this run lives under one directory, removed at exit.
struct ScratchRoot {
  fs::path path = fs::temp_directory_path() / ("gp_test_store_" + std::to_string(::getpid()));
  ~ScratchRoot() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
} scratch_root;

std::string fresh_db(const std::string& name) {
  const fs::path dir = scratch_root.path;
  fs::create_directories(dir);
  const fs::path p = dir / (name + ".sqlite");
  for (const char* ext : {"", "-wal", "-shm"}) fs::remove(fs::path(p.string() + ext));
  return p.string();
}

std::int64_t count(Store& st, const std::string& sql) {
  Statement s = st.database().prepare(sql);
  REQUIRE(s.step());
  return s.column_int64(0);
}

// E_eff = 3 K (1 - 2 nu) / (2 - 2 nu^2), K = 1.24 k/d, nu = 1/4 (the paper's normalisation).
constexpr double K = 1.24, nu = 0.25;
const double E_eff = 3.0 * K * (1.0 - 2.0 * nu) / (2.0 - 2.0 * nu * nu);

JobRow compact_job(std::int64_t campaign, const std::string& id, double eps_p, std::int64_t seed) {
  JobRow j;
  j.id = id;
  j.campaign_id = campaign;
  j.kind = JobKind::compact;
  // the planner's form: the canonical string the id hashes, and where the job's variant stood
  j.canonical = "eps_p=" + std::to_string(eps_p);
  j.params = "{\"eps_p\": " + std::to_string(eps_p) + ", \"variant\": 0}";
  j.eps_p = eps_p;
  j.seed = seed;
  return j;
}

TimeseriesRow sample(std::int64_t step, double pressure, double phi, double strain) {
  TimeseriesRow r;
  r.step = step;
  r.time = 0.1 * double(step);
  r.strain = strain;
  r.phi = phi;
  r.pressure = pressure;
  for (int k = 0; k < 3; ++k) r.p[k] = pressure;
  r.contacts = 10 * step;
  r.frac_plastic = 0.001 * double(step);
  r.max_strain = 0.01;
  return r;
}

}  // namespace

TEST_CASE("The embedded schema is schemas/results.sql as it is in the source tree", "[store]") {
  std::ifstream in(std::string(GP_SOURCE_DIR) + "/schemas/results.sql");
  REQUIRE(in);
  std::stringstream ss;
  ss << in.rdbuf();
  CHECK(results_schema_sql() == ss.str());
}

TEST_CASE("The results database runs in WAL mode with foreign keys on - and reopens without change", "[store]") {
  const std::string path = fresh_db("wal");
  {
    Store st = Store::open(path);
    CHECK(st.database().journal_mode() == "wal");
    CHECK(count(st, "PRAGMA foreign_keys") == 1);
    CHECK(count(st, "PRAGMA user_version") == 5);  // schema version 5 (schemas/results.sql)
    CHECK(count(st, "PRAGMA busy_timeout") == Database::busy_timeout_ms);
    st.upsert_campaign({"c", "c.yaml", "spec"});
  }
  Store again = Store::open(path);  // the schema applies again without error or loss
  CHECK(count(again, "SELECT count(*) FROM campaigns") == 1);
  Store ro = Store::open(path, OpenMode::read_only);
  CHECK(ro.database().read_only());
  CHECK_THROWS_AS(ro.upsert_campaign({"d", "d.yaml", "spec"}), SqlError);
}

TEST_CASE("A transaction that ends in an exception leaves no rows", "[store]") {
  Store st = Store::open(fresh_db("rollback"));
  try {
    Transaction t(st.database());
    st.database().prepare("INSERT INTO campaigns (name, file, spec) VALUES ('a', 'a.yaml', '')").run();
    CHECK(count(st, "SELECT count(*) FROM campaigns") == 1);  // visible inside
    throw std::runtime_error("job failed half-way");
  } catch (const std::runtime_error&) {
  }
  CHECK(count(st, "SELECT count(*) FROM campaigns") == 0);

  // a failing row inside append_timeseries rolls back the rows before it
  const std::int64_t c = st.upsert_campaign({"c", "c.yaml", ""});
  st.insert_job_if_absent(compact_job(c, "j1", 0.1, 1));
  std::vector<TimeseriesRow> rows = {sample(1, 0.1, 0.6, 0.0), sample(2, 0.2, 0.61, 0.001),
                                     sample(2, 0.3, 0.62, 0.002)};
  CHECK_THROWS_AS(st.append_timeseries("j1", rows), SqlError);
  CHECK(count(st, "SELECT count(*) FROM timeseries") == 0);
  // and a committed one stays
  {
    Transaction t(st.database());
    st.database().prepare("INSERT INTO events (level, message) VALUES ('info', 'kept')").run();
    t.commit();
  }
  CHECK(count(st, "SELECT count(*) FROM events") == 1);
}

TEST_CASE("Errors name the SQL and SQLite's message", "[store]") {
  Store st = Store::open(fresh_db("errors"));
  CHECK_THROWS_WITH(st.database().prepare("SELECT nope FROM jobs"),
                    Catch::Contains("no such column: nope") && Catch::Contains("SELECT nope FROM jobs"));
  // a time series row for a job that does not exist violates the foreign key
  CHECK_THROWS_WITH(st.append_timeseries("ghost", std::vector<TimeseriesRow>{sample(1, 0, 0, 0)}),
                    Catch::Contains("FOREIGN KEY"));
  CHECK_THROWS_AS(st.set_job_status("ghost", JobStatus::done), std::invalid_argument);
  CHECK_THROWS_WITH(st.query("DELETE FROM jobs"), Catch::Contains("refused"));
}

TEST_CASE("Submitting a job whose id exists reuses it: one row - status kept", "[store]") {
  Store st = Store::open(fresh_db("jobs"));
  const std::int64_t c1 = st.upsert_campaign({"paper", "paper.yaml", "v1"});
  CHECK(st.upsert_campaign({"paper", "paper.yaml", "v2"}) == c1);  // same name: same campaign, spec updated
  const std::int64_t c2 = st.upsert_campaign({"paper-extended", "ext.yaml", "v1"});
  CHECK(c2 != c1);

  CHECK(st.insert_job_if_absent(compact_job(c1, "abc123", 0.1, 7)));
  st.start_job("abc123", "node1", 3);
  st.finish_job("abc123", JobStatus::done, 12.5, 1000);
  CHECK_FALSE(st.insert_job_if_absent(compact_job(c1, "abc123", 0.1, 7)));
  CHECK_FALSE(st.insert_job_if_absent(compact_job(c2, "abc123", 0.1, 7)));  // shared with an extended campaign
  CHECK(count(st, "SELECT count(*) FROM jobs") == 1);
  JobRow other = compact_job(c1, "abc123", 0.2, 7);  // same id, other parameters: a planner bug
  CHECK_THROWS_AS(st.insert_job_if_absent(other), std::logic_error);
  // The same canonical parameters with the variant elsewhere in the list (a
  // sweep value added before it): the same job, its first params kept.
  JobRow moved = compact_job(c1, "abc123", 0.1, 7);
  moved.params = "{\"eps_p\": " + std::to_string(0.1) + ", \"variant\": 4}";
  CHECK_FALSE(st.insert_job_if_absent(moved));
  CHECK(count(st, "SELECT count(*) FROM jobs WHERE id = 'abc123' AND json_extract(params, '$.variant') = 0") == 1);
  CHECK(count(st, "SELECT count(*) FROM campaign_jobs") == 2);
  const auto j = st.job("abc123");
  REQUIRE(j);
  CHECK(j->status == JobStatus::done);
  CHECK(j->attempts == 1);
  CHECK(j->host == "node1");
  CHECK(j->rank == 3);
  CHECK(j->wall_seconds == 12.5);
  CHECK(j->particle_steps == 1000);
  CHECK(j->row.campaign_id == c1);

  CHECK(st.insert_job_if_absent(compact_job(c1, "def456", 0.02, 7)));
  st.set_job_status("def456", JobStatus::waiting);
  CHECK(st.jobs_with_status({JobStatus::waiting}).size() == 1);
  CHECK(st.jobs_with_status({JobStatus::done, JobStatus::waiting}).size() == 2);
  CHECK(st.jobs_with_status({JobStatus::pending}).empty());
  st.start_job("def456", "node2", 0);
  st.finish_job("def456", JobStatus::interrupted, 1.0, 10);
  st.start_job("def456", "node2", 0);
  st.finish_job("def456", JobStatus::failed, 2.0, 20, "diverged");
  const auto k = st.job("def456");
  CHECK(k->attempts == 2);
  CHECK(k->wall_seconds == 3.0);
  CHECK(k->particle_steps == 30);
  CHECK(k->error == "diverged");
  CHECK_THROWS_AS(st.finish_job("def456", JobStatus::running, 0, 0), std::invalid_argument);
}

TEST_CASE("The views give P/E_eff - moduli and P/K against 3 eps from the stored rows", "[store]") {
  Store st = Store::open(fresh_db("views"));
  const std::int64_t c = st.upsert_campaign({"c", "c.yaml", ""});
  st.insert_job_if_absent(compact_job(c, "j", 0.05, 2));
  const double P = 0.0371, phi = 0.7125, strain = 0.0213;
  st.append_timeseries("j", std::vector<TimeseriesRow>{sample(100, P, phi, strain)});
  // tolerances: the SQL and the C++ evaluate the same closed form in IEEE
  // doubles, possibly in another order: a few ulp
  const double tol = 4e-16;

  Statement v = st.database().prepare("SELECT eps_p, seed, phi, p_over_eeff FROM pressure_vs_phi");
  REQUIRE(v.step());
  CHECK(v.column_double(0) == 0.05);
  CHECK(v.column_int64(1) == 2);
  CHECK(v.column_double(2) == phi);
  CHECK(v.column_double(3) == Approx(P / E_eff).epsilon(tol));
  CHECK_FALSE(v.step());
  CHECK(count(st, "SELECT count(*) FROM paper_constants WHERE abs(E_eff - 0.992) < 1e-15") == 1);  // 1.86/1.875

  Statement g = st.database().prepare("SELECT p_over_eeff FROM timeseries");
  REQUIRE(g.step());
  CHECK(g.column_double(0) == Approx(P / E_eff).epsilon(tol));

  Statement b = st.database().prepare("SELECT volumetric_strain, p_over_k FROM bulk_pressure_vs_strain");
  REQUIRE(b.step());
  CHECK(b.column_double(0) == Approx(3 * strain).epsilon(tol));
  CHECK(b.column_double(1) == Approx(P / K).epsilon(tol));

  MeasurementRow m;
  m.job_id = "j";
  m.target_phi = 0.7;
  m.phi = 0.70012;
  m.phi_err = 1e-4;
  m.K_P = 0.21;
  m.G_P = 0.09;
  m.nu_P = 0.31;
  m.pressure = P;
  st.insert_measurement(m);
  m.K_P = 0.22;  // a re-measurement replaces
  st.insert_measurement(m);
  Statement mv = st.database().prepare("SELECT K_P, K_P_over_eeff, G_P_over_eeff, nu_P, K_P_err FROM moduli_vs_phi");
  REQUIRE(mv.step());
  CHECK(mv.column_double(0) == 0.22);
  CHECK(mv.column_double(1) == Approx(0.22 / E_eff).epsilon(tol));
  CHECK(mv.column_double(2) == Approx(0.09 / E_eff).epsilon(tol));
  CHECK(mv.column_double(3) == 0.31);
  CHECK(std::isnan(mv.column_double(4)));  // not measured: NULL
  CHECK_FALSE(mv.step());

  // a row without phi does not appear on the phi curves
  TimeseriesRow no_phi = sample(200, P, NAN, strain);
  st.append_timeseries("j", std::vector<TimeseriesRow>{no_phi});
  CHECK(count(st, "SELECT count(*) FROM pressure_vs_phi") == 1);
  CHECK(count(st, "SELECT count(*) FROM frac_plastic_vs_phi") == 1);
  CHECK(count(st, "SELECT count(*) FROM bulk_pressure_vs_strain") == 2);
}

TEST_CASE("Copied time series are marked with the job they come from - and rewind drops rows after a checkpoint",
          "[store]") {
  Store st = Store::open(fresh_db("share"));
  const std::int64_t c = st.upsert_campaign({"c", "c.yaml", ""});
  for (const char* id : {"elastic", "plastic1", "plastic2"}) st.insert_job_if_absent(compact_job(c, id, 0.1, 1));
  std::vector<TimeseriesRow> rows;
  for (int k = 1; k <= 10; ++k) rows.push_back(sample(k * 10, 0.001 * k, 0.6 + 0.001 * k, 0.001 * k));
  st.append_timeseries("elastic", rows);
  CHECK(st.copy_timeseries("elastic", "plastic1", 60) == 6);
  CHECK(st.copy_timeseries("plastic1", "plastic2", 40) == 4);  // a copy of a copy names the original
  const auto p2 = st.timeseries("plastic2");
  REQUIRE(p2.size() == 4);
  for (const auto& r : p2) CHECK(r.shared_from == "elastic");
  const auto p1 = st.timeseries("plastic1");
  REQUIRE(p1.size() == 6);
  CHECK(std::memcmp(&p1[5].pressure, &rows[5].pressure, sizeof(double)) == 0);
  CHECK(!st.timeseries("elastic")[0].shared_from);
  st.set_branch("plastic1", "elastic", 60);
  CHECK(st.job("plastic1")->branch_step == 60);

  // resume protocol: rows after the checkpoint's step go, the rest stay
  st.rewind_job("elastic", 50);
  CHECK(st.timeseries("elastic").size() == 5);
  st.append_timeseries("elastic", std::vector<TimeseriesRow>(rows.begin() + 5, rows.end()));
  CHECK(st.timeseries("elastic").size() == 10);
}

TEST_CASE("Histograms - checkpoints and events are stored and read back", "[store]") {
  Store st = Store::open(fresh_db("misc"));
  const std::int64_t c = st.upsert_campaign({"c", "c.yaml", ""});
  st.insert_job_if_absent(compact_job(c, "j", 0.1, 1));
  st.insert_histogram({"j", 0.7, HistogramKind::tension, {0.0, 0.01, 0.02}, {5, 3}});
  st.insert_histogram({"j", 0.7, HistogramKind::tension, {0.0, 0.01, 0.02, 0.03}, {5, 3, 1}});  // replaces
  CHECK(count(st, "SELECT count(*) FROM histograms") == 3);
  CHECK(count(st, "SELECT sum(count) FROM histograms") == 9);
  CHECK_THROWS_AS(st.insert_histogram({"j", 0.7, HistogramKind::linear, {0.0, 0.01}, {5, 3}}), std::invalid_argument);

  st.insert_checkpoint({"j", 100, 10.0, 0.001, 0.004, "/tmp/j.000000000100.h5", true});
  st.insert_checkpoint({"j", 200, 20.0, 0.002, 0.008, "/tmp/j.000000000200.h5", true});
  st.mark_checkpoint_bad("j", 200);
  const auto cps = st.checkpoints("j");
  REQUIRE(cps.size() == 2);
  CHECK(cps[0].step == 200);
  CHECK_FALSE(cps[0].checksum_ok);
  CHECK(cps[1].checksum_ok);

  st.log_event(Level::warn, "checkpoint j.000000000200.h5 damaged, resumed from step 100", "j");
  st.log_event(Level::info, "campaign started");
  CHECK(st.events().size() == 2);
  const auto ev = st.events("j");
  REQUIRE(ev.size() == 1);
  CHECK(ev[0].level == "warn");
}

TEST_CASE("Query results format as CSV and JSON with quoting and exact reals", "[store]") {
  Store st = Store::open(fresh_db("query"));
  const QueryResult r = st.query("SELECT 1 AS n, 0.1 AS x, 'a,\"b\"' AS s, NULL AS z, 'line\nbreak' AS t");
  REQUIRE(r.rows.size() == 1);
  CHECK(gp::cli::to_csv(r) == "n,x,s,z,t\n1,0.1,\"a,\"\"b\"\"\",,\"line\nbreak\"\n");
  CHECK(gp::cli::to_json(r) ==
        "[\n {\"n\": 1, \"x\": 0.1, \"s\": \"a,\\\"b\\\"\", \"z\": null, \"t\": \"line\\nbreak\"}\n]\n");
  // reals are printed so that they read back to the same double
  const QueryResult third = st.query("SELECT 1.0 / 3.0");
  CHECK(std::stod(third.rows[0][0].value) == 1.0 / 3.0);
  CHECK(gp::cli::to_table(r).find("NULL") != std::string::npos);
}
