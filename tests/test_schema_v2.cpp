// Issue 23: the results schema's version 2: timeseries.phi_err and
// phi_points (added to an older database when opened read-write) and the
// analysis table of tools/analyse (schemas/results.sql).
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "campaign/store/database.hpp"
#include "campaign/store/results_schema.hpp"
#include "campaign/store/store.hpp"
#include "campaign_fixture.hpp"

using namespace gp;
namespace fs = std::filesystem;

namespace {

// The schema as version 1 had it: today's without the two columns of version 2
// (and the one of version 5).
std::string schema_v1() {
  std::string s(store::results_schema_sql());
  for (const char* line : {"  phi_err     REAL,", "  phi_points  INTEGER,", "  rate        REAL,"}) {
    const std::size_t at = s.find(line);
    REQUIRE(at != std::string::npos);
    s.erase(at, s.find('\n', at) + 1 - at);
  }
  return s;
}

std::vector<std::string> columns_of(store::Database& db, const std::string& table) {
  std::vector<std::string> out;
  store::Statement s = db.prepare("SELECT name FROM pragma_table_xinfo('" + table + "') ORDER BY cid");
  while (s.step()) out.push_back(s.column_text(0));
  return out;
}

}  // namespace

TEST_CASE(
    "A database of schema version 1 gains timeseries.phi_err and phi_points when opened read-write - its rows read "
    "back",
    "[store]") {
  const fs::path dir = gp_test::scratch_dir("store_v1");
  const fs::path old_db = dir / "v1.sqlite";
  {
    store::Database db(old_db.string());
    db.exec(schema_v1());
    db.exec(
        "INSERT INTO campaigns (id, name, file, spec) VALUES (1, 'c', 'c.yaml', 'spec');"
        "INSERT INTO jobs (id, campaign_id, kind, params) VALUES ('j', 1, 'compact', '{}');"
        "INSERT INTO campaign_jobs VALUES (1, 'j');"
        "INSERT INTO timeseries (job_id, step, time, strain, phi, pressure, pxx, pyy, pzz, pxy, pxz, pyz, "
        "e_kinetic, e_bond, e_contact, contacts, frac_plastic, max_strain) "
        "VALUES ('j', 0, 0, 0, 0.6, 1e-3, 1e-3, 1e-3, 1e-3, 0, 0, 0, 0, 0, 0, 12, 0, 0.01)");
    const auto cols = columns_of(db, "timeseries");
    REQUIRE(std::find(cols.begin(), cols.end(), "phi_err") == cols.end());
  }
  // Read-only (status, query, export) it stays as it is and reads as "not known".
  {
    store::Store s = store::Store::open(old_db.string(), store::OpenMode::read_only);
    const auto rows = s.timeseries("j");
    REQUIRE(rows.size() == 1);
    CHECK(std::isnan(rows[0].phi_err));
    CHECK(rows[0].phi_points == 0);
  }
  store::Store s = store::Store::open(old_db.string());
  // The same columns, in the same order, as a database made by today's schema.
  const fs::path new_db = dir / "v2.sqlite";
  store::Store fresh = store::Store::open(new_db.string());
  CHECK(columns_of(s.database(), "timeseries") == columns_of(fresh.database(), "timeseries"));
  // The old row: NULL in both.
  auto rows = s.timeseries("j");
  REQUIRE(rows.size() == 1);
  CHECK(std::isnan(rows[0].phi_err));
  CHECK(rows[0].phi_points == 0);
  CHECK(rows[0].phi == 0.6);
  // New rows carry them; NaN and 0 are stored as NULL.
  store::TimeseriesRow a, b;
  a.step = 50;
  a.phi = 0.61;
  a.phi_err = 0.0034567890123;
  a.phi_points = 20000;
  b.step = 100;
  b.phi = NAN;
  s.append_timeseries("j", std::vector<store::TimeseriesRow>{a, b});
  rows = s.timeseries("j");
  REQUIRE(rows.size() == 3);
  CHECK(rows[1].phi_err == a.phi_err);  // exact: a REAL round-trips its bits
  CHECK(rows[1].phi_points == 20000);
  CHECK(std::isnan(rows[2].phi_err));
  CHECK(rows[2].phi_points == 0);
  store::Statement q = s.database().prepare(
      "SELECT COUNT(*) FROM timeseries WHERE job_id = 'j' AND phi_err IS NULL AND phi_points IS NULL");
  REQUIRE(q.step());
  CHECK(q.column_int64(0) == 2);
  // Copies (shared trajectories) carry them.
  s.insert_job_if_absent({"k", 1, store::JobKind::compact, std::nullopt, "{}", 0.1, 1, store::JobStatus::pending, "k"});
  CHECK(s.copy_timeseries("j", "k", 100) == 3);
  const auto copied = s.timeseries("k");
  REQUIRE(copied.size() == 3);
  CHECK(copied[1].phi_err == a.phi_err);
  CHECK(copied[1].phi_points == 20000);
  // Opening again changes nothing.
  const auto before = columns_of(s.database(), "timeseries");
  store::Store again = store::Store::open(old_db.string());
  CHECK(columns_of(again.database(), "timeseries") == before);
}

TEST_CASE("The analysis table tools/analyse writes is defined in schemas/results.sql - as the Python defines it",
          "[store]") {
  std::ifstream in(std::string(GP_SOURCE_DIR) + "/tools/grainpress_analysis/analysis.py");
  REQUIRE(in);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string py = ss.str();
  const std::string open = "ANALYSIS_SCHEMA = \"\"\"\n";
  const std::size_t a = py.find(open);
  REQUIRE(a != std::string::npos);
  const std::size_t b = py.find("\"\"\"", a + open.size());
  REQUIRE(b != std::string::npos);
  const std::string python_sql = py.substr(a + open.size(), b - a - open.size());
  REQUIRE(python_sql.find("CREATE TABLE IF NOT EXISTS analysis (") == 0);
  const std::string schema(store::results_schema_sql());
  CHECK(schema.find("-- analysis table: begin\n" + python_sql + "-- analysis table: end\n") != std::string::npos);
  // And a database made by the store has it.
  const fs::path dir = gp_test::scratch_dir("store_analysis");
  store::Store s = store::Store::open((dir / "a.sqlite").string());
  CHECK(columns_of(s.database(), "analysis") ==
        std::vector<std::string>{"campaign", "quantity", "eps_p", "value", "uncertainty", "range_lo", "range_hi",
                                 "residual", "n_points", "paper_value", "method", "created"});
}
