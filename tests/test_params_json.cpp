// jobs.params as nested JSON beside jobs.canonical (schema 4,
// campaign/store/params_json.hpp): what the planner stores, what SQL reads
// from it, and the migration of a schema-3 database.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "campaign/plan/plan.hpp"
#include "campaign/spec/load_campaign.hpp"
#include "campaign/store/database.hpp"
#include "campaign/store/params_json.hpp"
#include "campaign/store/results_schema.hpp"
#include "campaign/store/store.hpp"
#include "campaign_fixture.hpp"

using namespace gp;
namespace fs = std::filesystem;

namespace {

// The tiny campaign's plan (tests/campaign_fixture.hpp): builds, compactions, measurements.
campaign::Plan tiny_plan(const fs::path& dir) {
  return campaign::make_plan(
      campaign::load_campaign(gp_test::write_campaign(dir, gp_test::tiny_campaign_text("[1.0, 0.02]")).string()));
}

// The schema as version 3 had it: today's without jobs.canonical (4) and
// timeseries.rate (5), version 3.
std::string schema_v3() {
  std::string s(store::results_schema_sql());
  const std::size_t s4 = s.find(",\n  -- Schema 4, last");
  REQUIRE(s4 != std::string::npos);
  s.erase(s4, s.find("\n);", s4) - s4);
  const std::size_t rate = s.find("  rate        REAL,");  // timeseries.rate: schema 5
  REQUIRE(rate != std::string::npos);
  s.erase(rate, s.find('\n', rate) + 1 - rate);
  const std::size_t v = s.find("PRAGMA user_version = 5");
  REQUIRE(v != std::string::npos);
  s.replace(v, 23, "PRAGMA user_version = 3");
  return s;
}

// params as schema 3 stored it (campaign/plan/plan.cpp before schema 4).
std::string params_v3(const campaign::PlannedJob& j) {
  char phi[40];
  std::snprintf(phi, sizeof phi, "%.17g", j.target_phi);
  std::string s = "{\"canonical\": \"" + j.canonical + "\"";
  if (j.kind == store::JobKind::measure) s += ", \"target_phi\": " + std::string(phi);
  return s + ", \"variant\": " + std::to_string(j.variant) + "}";
}

std::vector<std::string> column_names(store::Database& db, const std::string& table) {
  std::vector<std::string> out;
  store::Statement s = db.prepare("SELECT name FROM pragma_table_xinfo('" + table + "') ORDER BY cid");
  while (s.step()) out.push_back(s.column_text(0));
  return out;
}

std::string one(store::Store& s, const std::string& sql) {
  const auto r = s.query(sql);
  REQUIRE(r.rows.size() == 1);
  return r.rows[0].at(0).value;
}

}  // namespace

TEST_CASE("A canonical string becomes nested JSON - tags as format - none as null and infinities as 1e999", "[store]") {
  CHECK(store::canonical_json(
            "gp-x-v1{a=1;b=model{k=0.10000000000000001;cap=r0};c=[seg{r=inf;u=none},seg{r=-inf;u=true}];"
            "d=[];e=[bonds,contacts];content_fnv1a64=0123456789012345}") ==
        "{\"format\":\"gp-x-v1\",\"a\":1,\"b\":{\"k\":0.10000000000000001,\"cap\":\"r0\"},"
        "\"c\":[{\"r\":1e999,\"u\":null},{\"r\":-1e999,\"u\":true}],\"d\":[],\"e\":[\"bonds\",\"contacts\"],"
        "\"content_fnv1a64\":\"0123456789012345\"}");
  // numbers as JSON writes them stay numbers; other words are strings
  CHECK(store::canonical_json("t{a=-0.5e-3;b=1E+5;c=01;d=1.;e=.5;f=1e;g=-;h=0x10;i=0}") ==
        "{\"a\":-0.5e-3,\"b\":1E+5,\"c\":\"01\",\"d\":\"1.\",\"e\":\".5\",\"f\":\"1e\",\"g\":\"-\",\"h\":\"0x10\","
        "\"i\":0}");
  CHECK(store::canonical_json("00ab|gp-measure-v1{phi_points=20}") ==
        "{\"parent\":\"00ab\",\"format\":\"gp-measure-v1\",\"phi_points\":20}");
  for (const char* bad : {"", "eps_p=0.1", "gp-x{a=1", "gp-x{a=1}}", "gp-x{a=1;a=2}", "gp-x{=1}", "gp-x{a=}",
                          "gp-x{format=1}", "a{b=[1,2}", "x|y"})
    CHECK_THROWS_AS(store::canonical_json(bad), std::invalid_argument);
  CHECK_THROWS_WITH(store::canonical_json("gp-x{a=1;a=2}"),
                    Catch::Contains("the key 'a' twice") && Catch::Contains("gp-x{a=1;a=2}"));
  CHECK(store::json_with("{}", "variant", "3") == "{\"variant\":3}");
  CHECK(store::json_with("{\"a\":1}", "variant", "3") == "{\"a\":1,\"variant\":3}");
}

TEST_CASE("The planner's jobs keep their canonical string and ids - and SQL reads their parameters with json_extract",
          "[store]") {
  const fs::path dir = gp_test::scratch_dir("params_json_plan");
  const campaign::Plan plan = tiny_plan(dir);
  store::Store s = store::Store::open((dir / "results.sqlite").string());
  const std::int64_t cid = s.upsert_campaign({"tiny", "tiny.yaml", "spec"});
  for (const campaign::PlannedJob& j : plan.jobs) REQUIRE(s.insert_job_if_absent(campaign::job_row(j, cid)));
  std::size_t compactions = 0, measures = 0;
  for (const campaign::PlannedJob& j : plan.jobs) {
    const std::string where = " FROM jobs WHERE id = '" + j.id + "'";
    CHECK(campaign::job_id_of(j.canonical) == j.id);
    CHECK(s.job_canonical(j.id) == j.canonical);
    CHECK(one(s, "SELECT json_valid(params)" + where) == "1");
    CHECK(one(s, "SELECT json_extract(params, '$.variant')" + where) == std::to_string(j.variant));
    if (j.kind == store::JobKind::compact) {
      ++compactions;
      // the tiny campaign's protocol and model (tests/campaign_fixture.hpp), as SQL reads them
      CHECK(one(s, "SELECT json_extract(params, '$.protocol.dt')" + where) == "0.1");
      CHECK(std::stod(one(s, "SELECT json_extract(params, '$.protocol.schedule[0].rate')" + where)) == 2.0e-4);
      CHECK(one(s, "SELECT json_extract(params, '$.protocol.stop.volumetric_strain')" + where) == "0.09");
      CHECK(one(s, "SELECT json_type(params, '$.protocol.stop.phi')" + where) == "null");
      CHECK(std::stod(one(s, "SELECT json_extract(params, '$.model.eps_p')" + where)) == j.eps_p);
      CHECK(one(s, "SELECT json_extract(params, '$.scene.kind')" + where) == "bulk");
      CHECK(one(s, "SELECT json_extract(params, '$.scene.format')" + where) == "gp-scene-v1");
      CHECK(one(s, "SELECT json_extract(params, '$.effects[0]')" + where) == "bonds");
      CHECK(one(s, "SELECT json_extract(params, '$.format')" + where) == "gp-compaction-v1");
    } else if (j.kind == store::JobKind::measure) {
      ++measures;
      CHECK(one(s, "SELECT json_extract(params, '$.parent')" + where) == j.parent);
      CHECK(one(s, "SELECT json_extract(params, '$.phi_points')" + where) == "20000");
      CHECK(std::stod(one(s, "SELECT json_extract(params, '$.target_phi')" + where)) == j.target_phi);
      CHECK(std::stod(one(s, "SELECT json_extract(params, '$.phi_target')" + where)) == j.target_phi);
    }
  }
  CHECK(compactions == 2);
  CHECK(measures == 4);
  // The same plan again: the same jobs (the canonical strings agree).
  for (const campaign::PlannedJob& j : plan.jobs) CHECK_FALSE(s.insert_job_if_absent(campaign::job_row(j, cid)));
}

TEST_CASE(
    "A schema-3 database gets jobs.canonical and nested params when opened read-write - as the planner writes them "
    "today",
    "[store]") {
  const fs::path dir = gp_test::scratch_dir("params_json_v3");
  const campaign::Plan plan = tiny_plan(dir);
  const fs::path db = dir / "v3.sqlite";
  {
    store::Database d(db.string());
    d.exec(schema_v3());
    d.exec("INSERT INTO campaigns (id, name, file, spec) VALUES (1, 'tiny', 'tiny.yaml', 'spec')");
    for (const campaign::PlannedJob& j : plan.jobs) {
      store::Statement ins = d.prepare(
          "INSERT INTO jobs (id, campaign_id, kind, parent_id, params, eps_p, seed) "
          "VALUES (?1, 1, ?2, ?3, ?4, ?5, 3)");
      ins.bind(1, j.id)
          .bind(2, store::to_string(j.kind))
          .bind(3, j.parent.empty() ? std::optional<std::string>() : j.parent);
      ins.bind(4, params_v3(j)).bind(5, j.kind == store::JobKind::build ? std::optional<double>() : j.eps_p);
      ins.run();
      d.prepare("INSERT INTO campaign_jobs VALUES (1, ?1)").bind(1, j.id).run();
    }
    // a hand-made row whose string is not of the canonical grammar, and one without any
    d.exec(
        "INSERT INTO jobs (id, campaign_id, kind, params) VALUES ('odd', 1, 'compact', '{\"canonical\": \"eps_p=0.1\", "
        "\"variant\": 7}');"
        "INSERT INTO jobs (id, campaign_id, kind, params) VALUES ('bare', 1, 'compact', '{}');");
  }
  // Read-only (status, query): unchanged, and the canonical string still found in params.
  {
    store::Store ro = store::Store::open(db.string(), store::OpenMode::read_only);
    CHECK_FALSE(ro.has_column("jobs", "canonical"));
    CHECK(ro.job_canonical(plan.jobs.front().id) == plan.jobs.front().canonical);
  }
  store::Store s = store::Store::open(db.string());
  CHECK(one(s, "PRAGMA user_version") == "5");
  {
    store::Store fresh = store::Store::open((dir / "fresh.sqlite").string());
    CHECK(column_names(s.database(), "jobs") == column_names(fresh.database(), "jobs"));
  }
  for (const campaign::PlannedJob& j : plan.jobs) {
    const std::string where = " FROM jobs WHERE id = '" + j.id + "'";
    CHECK(s.job_canonical(j.id) == j.canonical);
    CHECK(one(s, "SELECT canonical" + where) == j.canonical);
    // byte for byte what the planner stores in a new database
    CHECK(one(s, "SELECT params" + where) == campaign::params_json(j));
    if (j.kind == store::JobKind::compact)
      CHECK(one(s, "SELECT json_extract(params, '$.protocol.dt')" + where) == "0.1");
  }
  CHECK(one(s, "SELECT canonical FROM jobs WHERE id = 'odd'") == "eps_p=0.1");
  CHECK(one(s, "SELECT params FROM jobs WHERE id = 'odd'") == "{\"variant\":7}");
  CHECK(one(s, "SELECT canonical || '|' || params FROM jobs WHERE id = 'bare'") == "|{}");
  // The planner's jobs are the stored ones (the canonical strings agree), and
  // a second read-write open changes nothing.
  const std::int64_t cid = s.upsert_campaign({"tiny", "tiny.yaml", "spec"});
  for (const campaign::PlannedJob& j : plan.jobs) CHECK_FALSE(s.insert_job_if_absent(campaign::job_row(j, cid)));
  const std::string before = gp::cli::to_csv(s.query("SELECT * FROM jobs ORDER BY id"));
  store::Store again = store::Store::open(db.string());
  CHECK(gp::cli::to_csv(again.query("SELECT * FROM jobs ORDER BY id")) == before);
}
