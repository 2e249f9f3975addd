// The adaptive rate schedule in a campaign (issue 24): the rate column of
// the time series, within the bounds; a kill inside an adaptive segment
// resumes to the same bits and rows; targets judged on the phi of many
// points near them land within the stated error; the schema-5 migration.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "campaign/cli/format.hpp"
#include "campaign/run/jobs.hpp"
#include "campaign/store/database.hpp"
#include "campaign/store/results_schema.hpp"
#include "campaign_fixture.hpp"

using namespace gp_test;

namespace {

// The tiny cube of campaign_fixture.hpp with an adaptive segment from step 0
// to the volumetric stop: I = 1e-3 (the rate climbs from 1e-5 to about
// 1.7e-4 at P = 0.037), rows every 50 steps.
std::string adaptive_text() {
  std::string text = tiny_campaign_text("[1.0]", "[0.665, 0.68]");
  const std::string seg = "    - {rate: 2.0e-4}\n";
  text.replace(text.find(seg), seg.size(),
               "    - {adaptive: {inertial_number: 1.0e-3, rate_min: 1.0e-5, rate_max: 2.0e-4}}\n");
  return text;
}

std::string rates_of(const fs::path& db) {
  gp::store::Store s = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
  return gp::cli::to_csv(s.query("SELECT job_id, step, rate FROM timeseries ORDER BY job_id, step"));
}

}  // namespace

TEST_CASE(
    "An adaptive segment records its rate at every row within its bounds - and a kill inside it resumes to the same "
    "bits and rows",
    "[adaptive][run][resume]") {
  const fs::path dir = scratch_dir("adaptive");
  const fs::path file = write_campaign(dir, adaptive_text());
  const fs::path ref = dir / "ref";
  REQUIRE(grainpress("run " + file.string() + " --workdir " + ref.string() + " --threads 1") == 0);
  const fs::path db = ref / "results.sqlite";
  const std::int64_t rows = count(db, "SELECT COUNT(*) FROM timeseries");
  REQUIRE(rows > 20);
  CHECK(count(db, "SELECT COUNT(*) FROM timeseries WHERE rate >= 1.0e-5 AND rate <= 2.0e-4") == rows);
  // at step 0 the cube is at rest (P ~ 0): the rate of the steps after it is rate_min
  CHECK(count(db, "SELECT COUNT(*) FROM timeseries WHERE step = 0 AND rate = 1.0e-5") == 1);
  // it climbs by at most 1.25 per row (a margin of round-off: the text of a REAL)
  CHECK(count(db,
              "SELECT COUNT(*) FROM timeseries a JOIN timeseries b ON b.job_id = a.job_id AND b.step = a.step + 50 "
              "WHERE b.rate > 1.25 * a.rate * (1 + 1e-12) OR b.rate < a.rate / 1.25 * (1 - 1e-12)") == 0);
  CHECK(count(db, "SELECT COUNT(*) FROM timeseries WHERE rate > 1.0e-4") > 0);  // it did adapt
  // The rows see it: the strain between two rows is the row's rate x 50 x dt (to round-off of the strain).
  CHECK(count(db,
              "SELECT COUNT(*) FROM timeseries a JOIN timeseries b ON b.job_id = a.job_id AND b.step = a.step + 50 "
              "WHERE abs((b.strain - a.strain) - a.rate * 5.0) > 1e-12") == 0);
  // Fewer steps than the bounds' worst: the stop (per-edge 0.03) at rate_min would take 30000.
  const std::int64_t steps = count(db, "SELECT MAX(step) FROM timeseries");
  CHECK(steps < 15000);

  // Killed inside the segment, after a strain checkpoint (every 0.005) and between rows.
  const fs::path work = dir / "killed";
  const std::int64_t kill = (steps / 2 / 50) * 50 + 27;
  CHECK(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 1",
                   "GRAINPRESS_TEST_KILL_AT=step:" + std::to_string(kill)) == -1);
  CHECK(count(work / "results.sqlite", "SELECT COUNT(*) FROM timeseries") < rows);
  REQUIRE(grainpress("run " + file.string() + " --workdir " + work.string() + " --threads 2") == 0);
  std::string why;
  CHECK(same_final_states(ref, work, &why));
  INFO(why);
  CHECK(results_of(db) == results_of(work / "results.sqlite"));
  CHECK(rates_of(db) == rates_of(work / "results.sqlite"));
}

TEST_CASE("A target is measured within its stated phi error of the target", "[adaptive][run]") {
  // The tiny cube at 2e-4 with rows every 10 steps (phi changes by ~3e-4 a
  // row), measured with 1e6 points. Near a target the crossing is judged on
  // a phi of near_threshold_points points (error e_near = sqrt(t (1 - t) /
  // N) at the target t): the crossing row's true phi is above t - 3 e_near
  // and below t + 3 e_near + that row's change of phi. The stated error of a
  // measurement at a target: 3 standard errors of the two phis (the
  // crossing's and the measurement's; 3: a 0.3% chance each) plus the row's
  // change of phi (from the tracked phis of the rows, 3 errors of each).
  std::string text = tiny_campaign_text("[1.0]", "[0.665, 0.68]");
  text.replace(text.find("thermo_every: 50"), 16, "thermo_every: 10");
  text.replace(text.find("points: 20000"), 13, "points: 1000000");
  text.replace(text.find("  moduli: {}\n"), 13, "");
  const fs::path dir = scratch_dir("target_error");
  const fs::path file = write_campaign(dir, text);
  REQUIRE(grainpress("run " + file.string() + " --workdir " + (dir / "w").string() + " --threads 2") == 0);
  gp::store::Store db = gp::store::Store::open((dir / "w" / "results.sqlite").string(), gp::store::OpenMode::read_only);
  const auto m =
      db.query("SELECT m.target_phi, m.phi, m.phi_err, m.step FROM measurements m ORDER BY m.target_phi").rows;
  REQUIRE(m.size() == 2);
  // the change of phi per row: a straight fit over the 151 rows' tracked phi (0.650 to 0.70 in 150 rows)
  const auto fit = db.query(
                         "SELECT (COUNT(*) * SUM(step * phi) - SUM(step) * SUM(phi)) / "
                         "(COUNT(*) * SUM(step * step) - SUM(step) * SUM(step)) * 10 FROM timeseries")
                       .rows;
  const double per_row = std::stod(fit.at(0).at(0).value);
  CHECK(per_row > 0);
  CHECK(per_row < 1e-3);
  for (const auto& r : m) {
    const double target = std::stod(r[0].value), phi = std::stod(r[1].value), err = std::stod(r[2].value);
    const double e_near = std::sqrt(target * (1 - target) / double(gp::run::near_threshold_points));
    const double stated = 3 * std::hypot(err, e_near) + per_row;
    INFO("target " << target << ": measured " << phi << " +- " << err << " at step " << r[3].value
                   << "; judged with +- " << e_near << ", phi per row " << per_row << ": stated error " << stated);
    CHECK(std::abs(phi - target) <= stated);
    CHECK(stated < 3e-3);  // against the 0.0035 of one tracked phi, and its bias of 0.004
  }
  // The crossings are logged with the phi they were judged on.
  CHECK(count(dir / "w" / "results.sqlite",
              "SELECT COUNT(*) FROM events WHERE message LIKE 'target phi % crossed at step %: phi % from 1000000 "
              "points%'") == 2);
}

TEST_CASE(
    "A database of schema version 3 gains timeseries.rate when opened read-write - and reads it as not known before",
    "[adaptive][store]") {
  const fs::path dir = scratch_dir("store_v3");
  const fs::path old_db = dir / "v3.sqlite";
  {
    std::string schema(gp::store::results_schema_sql());
    const std::size_t at = schema.find("  rate        REAL,");
    REQUIRE(at != std::string::npos);
    schema.erase(at, schema.find('\n', at) + 1 - at);
    gp::store::Database d(old_db.string());
    d.exec(schema);
    d.exec(
        "INSERT INTO campaigns (id, name, file, spec) VALUES (1, 'c', 'c.yaml', 'spec');"
        "INSERT INTO jobs (id, campaign_id, kind, params) VALUES ('j', 1, 'compact', '{}');"
        "INSERT INTO timeseries (job_id, step, time, strain, phi, pressure, pxx, pyy, pzz, pxy, pxz, pyz, "
        "e_kinetic, e_bond, e_contact, contacts, frac_plastic, max_strain) "
        "VALUES ('j', 0, 0, 0, 0.6, 1e-3, 1e-3, 1e-3, 1e-3, 0, 0, 0, 0, 0, 0, 12, 0, 0.01)");
  }
  {
    gp::store::Store s = gp::store::Store::open(old_db.string(), gp::store::OpenMode::read_only);
    const auto rows = s.timeseries("j");
    REQUIRE(rows.size() == 1);
    CHECK(std::isnan(rows[0].rate));
  }
  gp::store::Store s = gp::store::Store::open(old_db.string());
  gp::store::TimeseriesRow a;
  a.step = 50;
  a.rate = 1.2345678901234e-6;
  s.append_timeseries("j", std::vector<gp::store::TimeseriesRow>{a});
  const auto rows = s.timeseries("j");
  REQUIRE(rows.size() == 2);
  CHECK(std::isnan(rows[0].rate));
  CHECK(rows[1].rate == a.rate);  // a REAL round-trips its bits
  gp::store::Store fresh = gp::store::Store::open((dir / "v5.sqlite").string());
  CHECK(gp::cli::to_csv(s.query("SELECT name FROM pragma_table_xinfo('timeseries') ORDER BY cid")) ==
        gp::cli::to_csv(fresh.query("SELECT name FROM pragma_table_xinfo('timeseries') ORDER BY cid")));
}
