#include "campaign/store/store.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "campaign/store/params_json.hpp"
#include "campaign/store/results_schema.hpp"
#include "core/version.hpp"

namespace gp::store {

// ---------------------------------------------------------------------------
// Names of enumerations, as the schema's CHECK constraints spell them.

namespace {
constexpr std::string_view kind_names[] = {"build", "compact", "measure"};
constexpr std::string_view status_names[] = {"pending", "running", "interrupted", "done", "failed", "waiting"};
constexpr std::string_view histogram_names[] = {"compression", "tension", "linear"};
constexpr std::string_view level_names[] = {"debug", "info", "warn", "error"};
constexpr std::string_view artifact_names[] = {"scene", "checkpoint", "target", "snapshot", "branch", "ladder"};

template <class E, std::size_t N>
E from_name(std::string_view s, const std::string_view (&names)[N], const char* what) {
  for (std::size_t k = 0; k < N; ++k)
    if (names[k] == s) return E(k);
  std::string known;
  for (auto n : names) known += (known.empty() ? "" : ", ") + std::string(n);
  throw std::invalid_argument(std::string("unknown ") + what + " '" + std::string(s) + "' (expected one of " + known +
                              ")");
}
}  // namespace

std::string_view to_string(JobKind k) { return kind_names[int(k)]; }
std::string_view to_string(JobStatus s) { return status_names[int(s)]; }
std::string_view to_string(HistogramKind k) { return histogram_names[int(k)]; }
JobKind job_kind_from(std::string_view s) { return from_name<JobKind>(s, kind_names, "job kind"); }
JobStatus job_status_from(std::string_view s) { return from_name<JobStatus>(s, status_names, "job status"); }
std::string_view to_string(ArtifactKind k) { return artifact_names[int(k)]; }
ArtifactKind artifact_kind_from(std::string_view s) {
  return from_name<ArtifactKind>(s, artifact_names, "artifact kind");
}

// ---------------------------------------------------------------------------

namespace {
bool table_has_column(Database& db, std::string_view table, std::string_view column) {
  Statement s = db.prepare("SELECT COUNT(*) FROM pragma_table_info(?1) WHERE name = ?2");
  s.bind(1, table).bind(2, column);
  return s.step() && s.column_int64(0) > 0;
}

// Adds a column at the end of a table that exists and lacks it (a new
// database: the schema creates the table whole).
void add_column(Database& db, const char* table, const char* column, const char* type) {
  Statement exists = db.prepare("SELECT COUNT(*) FROM pragma_table_info(?1)");
  exists.bind(1, table);
  if (!exists.step() || exists.column_int64(0) == 0) return;
  if (!table_has_column(db, table, column))
    db.exec(std::string("ALTER TABLE ") + table + " ADD COLUMN " + column + " " + type);
}

// ---- schema 5: timeseries.rate (the adaptive rate schedule), one step of its own.
void migrate_to_5(Database& db) { add_column(db, "timeseries", "rate", "REAL"); }
// ---- end of schema 5

// Schema 1 -> 2 -> 3 -> 4 (schemas/results.sql): columns a CREATE TABLE IF NOT
// EXISTS cannot add to a table that exists. Added at the end of the table,
// where the schema declares them, before the schema's views are made again.
void add_missing_columns(Database& db) {
  struct Added {
    const char* table;
    const char* column;
    const char* type;
  };
  static constexpr Added added[] = {{"timeseries", "phi_err", "REAL"},
                                    {"timeseries", "phi_points", "INTEGER"},
                                    {"jobs", "program_version", "TEXT"},
                                    {"jobs", "canonical", "TEXT NOT NULL DEFAULT ''"}};
  for (const Added& a : added) add_column(db, a.table, a.column, a.type);
  migrate_to_5(db);
}

// Schema 3 -> 4: params' "canonical" to jobs.canonical, params rewritten as
// the nested JSON of it with the rest of the old params (variant,
// target_phi) kept. Rows already moved (canonical not empty) are left alone.
void move_canonical_out(Database& db) {
  if (!table_has_column(db, "jobs", "canonical")) return;
  Statement old = db.prepare(
      "SELECT id, json_extract(params, '$.canonical'), json_remove(params, '$.canonical') FROM jobs "
      "WHERE canonical = '' AND json_valid(params) AND json_type(params, '$.canonical') = 'text'");
  struct Row {
    std::string id, canonical, rest;
  };
  std::vector<Row> rows;  // read whole before the updates change what the query selects
  while (old.step()) rows.push_back({old.column_text(0), old.column_text(1), old.column_text(2)});
  Statement set = db.prepare("UPDATE jobs SET canonical = ?2, params = json_patch(?3, ?4) WHERE id = ?1");
  for (const Row& r : rows) {
    std::string nested = "{}";
    try {
      nested = canonical_json(r.canonical);
    } catch (const std::invalid_argument&) {
      // not of the canonical grammar (hand-made rows): the rest of params alone
    }
    set.bind(1, r.id).bind(2, r.canonical).bind(3, nested).bind(4, r.rest);
    set.run();
  }
}
}  // namespace

Store Store::open(const std::string& path, OpenMode mode) {
  Database db(path, mode);
  if (mode != OpenMode::read_only) {
    Transaction t(db);
    add_missing_columns(db);
    move_canonical_out(db);
    db.exec(results_schema_sql());
    t.commit();
  }
  return Store(std::move(db));
}

std::int64_t Store::upsert_campaign(const CampaignRow& c) {
  Transaction t(db_);
  Statement s = db_.prepare(
      "INSERT INTO campaigns (name, file, spec) VALUES (?1, ?2, ?3) "
      "ON CONFLICT (name) DO UPDATE SET file = excluded.file, spec = excluded.spec, "
      "updated = strftime('%Y-%m-%dT%H:%M:%fZ', 'now') RETURNING id");
  s.bind(1, c.name).bind(2, c.file).bind(3, c.spec);
  if (!s.step()) throw SqlError("sqlite: upsert of campaign '" + c.name + "' returned no id", SQLITE_ERROR);
  const std::int64_t id = s.column_int64(0);
  s.reset();
  t.commit();
  return id;
}

std::optional<std::int64_t> Store::campaign_id(std::string_view name) {
  Statement s = db_.prepare("SELECT id FROM campaigns WHERE name = ?1");
  s.bind(1, name);
  if (!s.step()) return std::nullopt;
  return s.column_int64(0);
}

bool Store::insert_job_if_absent(const JobRow& r) {
  Transaction t(db_);
  Statement ins = db_.prepare(
      "INSERT INTO jobs (id, campaign_id, kind, parent_id, params, eps_p, seed, status, canonical) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9) ON CONFLICT (id) DO NOTHING");
  ins.bind(1, r.id).bind(2, r.campaign_id).bind(3, to_string(r.kind)).bind(4, r.parent_id).bind(5, r.params);
  ins.bind(6, r.eps_p).bind(7, r.seed).bind(8, to_string(r.status)).bind(9, r.canonical);
  ins.run();
  const bool inserted = db_.changes() == 1;
  if (!inserted) {
    // The id is a hash of the canonical parameters: the same id with another
    // canonical string is a planner bug. Params (with the variant's
    // position in its campaign's list) stays as first planned: a campaign
    // that gains a sweep value in the middle of a list keeps its jobs.
    Statement q = db_.prepare("SELECT canonical, kind, canonical IS ?2 FROM jobs WHERE id = ?1");
    q.bind(1, r.id).bind(2, r.canonical);
    if (q.step() && (q.column_int64(2) != 1 || q.column_text(1) != to_string(r.kind)))
      throw std::logic_error("insert_job_if_absent: job '" + r.id + "' exists with other parameters (" +
                             q.column_text(0) + ") than now (" + r.canonical + ")");
  }
  db_.prepare("INSERT OR IGNORE INTO campaign_jobs (campaign_id, job_id) VALUES (?1, ?2)")
      .bind(1, r.campaign_id)
      .bind(2, r.id)
      .run();
  t.commit();
  return inserted;
}

namespace {
constexpr const char* job_columns =
    "id, campaign_id, kind, parent_id, params, eps_p, seed, status, attempts, error, host, rank, "
    "started, finished, wall_seconds, particle_steps, branched_from, branch_step";

std::optional<double> opt_double(const Statement& s, int i) {
  return s.column_is_null(i) ? std::nullopt : std::optional<double>(s.column_double(i));
}
std::optional<std::int64_t> opt_int(const Statement& s, int i) {
  return s.column_is_null(i) ? std::nullopt : std::optional<std::int64_t>(s.column_int64(i));
}

JobInfo job_from(const Statement& s) {
  JobInfo j;
  j.row.id = s.column_text(0);
  j.row.campaign_id = s.column_int64(1);
  j.row.kind = job_kind_from(s.column_text(2));
  j.row.parent_id = s.column_optional_text(3);
  j.row.params = s.column_text(4);
  j.row.eps_p = opt_double(s, 5);
  j.row.seed = opt_int(s, 6);
  j.status = job_status_from(s.column_text(7));
  j.row.status = j.status;
  j.attempts = s.column_int64(8);
  j.error = s.column_optional_text(9);
  j.host = s.column_optional_text(10);
  j.rank = opt_int(s, 11);
  j.started = s.column_optional_text(12);
  j.finished = s.column_optional_text(13);
  j.wall_seconds = s.column_double(14);
  j.particle_steps = s.column_int64(15);
  j.branched_from = s.column_optional_text(16);
  j.branch_step = opt_int(s, 17);
  return j;
}

void require_one(Database& db, std::string_view id, const char* what) {
  if (db.changes() != 1) throw std::invalid_argument(std::string(what) + ": no job with id '" + std::string(id) + "'");
}
}  // namespace

std::optional<JobInfo> Store::job(std::string_view id) {
  Statement s = db_.prepare(std::string("SELECT ") + job_columns + " FROM jobs WHERE id = ?1");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return job_from(s);
}

std::string Store::job_canonical(std::string_view id) {
  Statement s = db_.prepare(table_has_column(db_, "jobs", "canonical")
                                ? "SELECT canonical FROM jobs WHERE id = ?1"
                                : "SELECT json_extract(params, '$.canonical') FROM jobs WHERE id = ?1");
  s.bind(1, id);
  return s.step() ? s.column_text(0) : std::string();
}

std::vector<JobInfo> Store::jobs_with_status(std::span<const JobStatus> statuses) {
  std::vector<JobInfo> out;
  Statement s = db_.prepare(std::string("SELECT ") + job_columns + " FROM jobs WHERE status = ?1 ORDER BY created, id");
  for (JobStatus st : statuses) {
    s.bind(1, to_string(st));
    while (s.step()) out.push_back(job_from(s));
    s.reset();
  }
  return out;
}

std::vector<JobInfo> Store::campaign_jobs(std::int64_t cid) {
  std::vector<JobInfo> out;
  Statement s = db_.prepare(
      std::string("SELECT ") + job_columns +
      " FROM jobs WHERE id IN (SELECT job_id FROM campaign_jobs WHERE campaign_id = ?1) ORDER BY created, id");
  s.bind(1, cid);
  while (s.step()) out.push_back(job_from(s));
  return out;
}

std::vector<JobInfo> Store::current_jobs() {
  std::vector<JobInfo> out;
  Statement s = db_.prepare(std::string("SELECT ") + job_columns +
                            " FROM jobs WHERE id IN (SELECT job_id FROM campaign_jobs) ORDER BY created, id");
  while (s.step()) out.push_back(job_from(s));
  return out;
}

std::int64_t Store::retire_jobs(std::int64_t cid, std::span<const std::string> ids) {
  Transaction t(db_);
  std::int64_t retired = 0;
  Statement unlink = db_.prepare("DELETE FROM campaign_jobs WHERE campaign_id = ?1 AND job_id = ?2");
  Statement held = db_.prepare("SELECT COUNT(*) FROM campaign_jobs WHERE job_id = ?1");
  Statement settle = db_.prepare(
      "UPDATE jobs SET status = CASE status WHEN 'running' THEN 'interrupted' WHEN 'waiting' THEN 'pending' "
      "ELSE status END WHERE id = ?1");
  Statement event = db_.prepare("INSERT INTO events (job_id, level, message) VALUES (?1, 'info', ?2)");
  for (const std::string& id : ids) {
    unlink.bind(1, cid).bind(2, id).run();
    held.bind(1, id);
    held.step();
    const bool still = held.column_int64(0) > 0;
    held.reset();
    if (!still) {
      settle.bind(1, id).run();
      ++retired;
    }
    event.bind(1, id)
        .bind(2, still ? "taken out of campaign " + std::to_string(cid) + "'s plan (another campaign still holds it)"
                       : "retired: no longer in the plan of campaign " + std::to_string(cid))
        .run();
  }
  t.commit();
  return retired;
}

std::vector<JobInfo> Store::all_jobs() {
  std::vector<JobInfo> out;
  Statement s = db_.prepare(std::string("SELECT ") + job_columns + " FROM jobs ORDER BY created, id");
  while (s.step()) out.push_back(job_from(s));
  return out;
}

void Store::set_job_status(std::string_view id, JobStatus st, std::string_view error) {
  Transaction t(db_);
  Statement s = db_.prepare("UPDATE jobs SET status = ?2, error = ?3 WHERE id = ?1");
  s.bind(1, id).bind(2, to_string(st));
  error.empty() ? s.bind(3, nullptr) : s.bind(3, error);
  s.run();
  require_one(db_, id, "set_job_status");
  t.commit();
}

void Store::start_job(std::string_view id, std::string_view host, int rank) {
  Transaction t(db_);
  db_.prepare(
         "UPDATE jobs SET status = 'running', attempts = attempts + 1, host = ?2, rank = ?3, error = NULL, "
         "started = strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), finished = NULL, program_version = ?4 WHERE id = ?1")
      .bind(1, id)
      .bind(2, host)
      .bind(3, rank)
      .bind(4, gp::version_string())
      .run();
  require_one(db_, id, "start_job");
  t.commit();
}

void Store::finish_job(std::string_view id, JobStatus st, double wall_seconds, std::int64_t particle_steps,
                       std::string_view error) {
  if (st != JobStatus::done && st != JobStatus::failed && st != JobStatus::interrupted)
    throw std::invalid_argument("finish_job: status must be done, failed or interrupted, not " +
                                std::string(to_string(st)));
  Transaction t(db_);
  Statement s = db_.prepare(
      "UPDATE jobs SET status = ?2, error = ?3, finished = strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), "
      "wall_seconds = wall_seconds + ?4, particle_steps = particle_steps + ?5, program_version = ?6 WHERE id = ?1");
  s.bind(1, id).bind(2, to_string(st)).bind(4, wall_seconds).bind(5, particle_steps).bind(6, gp::version_string());
  error.empty() ? s.bind(3, nullptr) : s.bind(3, error);
  s.run();
  require_one(db_, id, "finish_job");
  t.commit();
  db_.checkpoint_wal();
}

void Store::set_branch(std::string_view id, std::string_view from_job, std::int64_t step) {
  Transaction t(db_);
  db_.prepare("UPDATE jobs SET branched_from = ?2, branch_step = ?3 WHERE id = ?1")
      .bind(1, id)
      .bind(2, from_job)
      .bind(3, step)
      .run();
  require_one(db_, id, "set_branch");
  t.commit();
}

bool Store::release_branch(std::string_view id, std::string_view trunk, std::int64_t step) {
  Transaction t(db_);
  Statement u = db_.prepare(
      "UPDATE jobs SET status = 'pending', branched_from = ?2, branch_step = ?3 WHERE id = ?1 AND status = 'waiting'");
  u.bind(1, id);
  if (step >= 0) u.bind(2, trunk).bind(3, step);
  else u.bind(2, nullptr).bind(3, nullptr);
  u.run();
  const bool changed = db_.changes() > 0;
  t.commit();
  return changed;
}

// ---------------------------------------------------------------------------
// Time series

namespace {
constexpr const char* ts_columns =
    "step, time, strain, phi, pressure, pxx, pyy, pzz, pxy, pxz, pyz, e_kinetic, e_bond, e_contact, "
    "contacts, frac_plastic, max_strain, phi_err, phi_points, rate";
}

void Store::append_timeseries(std::string_view job_id, std::span<const TimeseriesRow> rows) {
  Transaction t(db_);
  Statement s =
      db_.prepare(std::string("INSERT INTO timeseries (job_id, ") + ts_columns +
                  ") VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, "
                  "?19, ?20, ?21)");
  s.bind(1, job_id);
  for (const TimeseriesRow& r : rows) {
    s.bind(2, r.step).bind(3, r.time).bind(4, r.strain).bind(5, r.phi).bind(6, r.pressure);
    for (int k = 0; k < 6; ++k) s.bind(7 + k, r.p[k]);
    s.bind(13, r.e_kinetic).bind(14, r.e_bond).bind(15, r.e_contact).bind(16, r.contacts);
    s.bind(17, r.frac_plastic).bind(18, r.max_strain);
    s.bind(19, r.phi_err);  // NaN: NULL
    if (r.phi_points > 0) s.bind(20, r.phi_points);
    else s.bind(20, nullptr);
    s.bind(21, r.rate);  // NaN: NULL
    s.run();
  }
  t.commit();
}

std::int64_t Store::copy_timeseries(std::string_view from_job, std::string_view to_job, std::int64_t up_to_step) {
  Transaction t(db_);
  db_.prepare(std::string("INSERT INTO timeseries (job_id, ") + ts_columns + ", shared_from) SELECT ?2, " + ts_columns +
              ", COALESCE(shared_from, ?1) FROM timeseries WHERE job_id = ?1 AND step <= ?3")
      .bind(1, from_job)
      .bind(2, to_job)
      .bind(3, up_to_step)
      .run();
  const std::int64_t n = db_.changes();
  t.commit();
  return n;
}

std::int64_t Store::share_trunk_rows(std::string_view trunk, std::string_view branch, std::int64_t step) {
  Transaction t(db_);
  db_.prepare("DELETE FROM timeseries WHERE job_id = ?1").bind(1, branch).run();
  db_.prepare(std::string("INSERT INTO timeseries (job_id, ") + ts_columns + ", shared_from) SELECT ?2, " + ts_columns +
              ", COALESCE(shared_from, ?1) FROM timeseries WHERE job_id = ?1 AND step <= ?3")
      .bind(1, trunk)
      .bind(2, branch)
      .bind(3, step)
      .run();
  const std::int64_t n = db_.changes();
  db_.prepare("UPDATE jobs SET branched_from = ?2, branch_step = ?3 WHERE id = ?1")
      .bind(1, branch)
      .bind(2, trunk)
      .bind(3, step)
      .run();
  require_one(db_, branch, "share_trunk_rows");
  t.commit();
  return n;
}

std::vector<TimeseriesRow> Store::timeseries(std::string_view job_id) {
  std::vector<TimeseriesRow> out;
  // A version-1 database opened read-only has no phi_err and phi_points (a
  // read-write open adds them): read them as not known.
  const bool v2 = db_.read_only() ? table_has_column(db_, "timeseries", "phi_err") : true;
  std::string cols = ts_columns;
  // Likewise a version-3 or older one has no rate (schema 5).
  const bool v5 = db_.read_only() ? table_has_column(db_, "timeseries", "rate") : true;
  if (!v5) cols.replace(cols.find(", rate"), std::string::npos, ", NULL");
  if (!v2) cols.replace(cols.find("phi_err, phi_points"), std::string("phi_err, phi_points").size(), "NULL, NULL");
  Statement s = db_.prepare("SELECT " + cols + ", shared_from FROM timeseries WHERE job_id = ?1 ORDER BY step");
  s.bind(1, job_id);
  while (s.step()) {
    TimeseriesRow r;
    r.step = s.column_int64(0);
    r.time = s.column_double(1);
    r.strain = s.column_double(2);
    r.phi = s.column_double(3);
    r.pressure = s.column_double(4);
    for (int k = 0; k < 6; ++k) r.p[k] = s.column_double(5 + k);
    r.e_kinetic = s.column_double(11);
    r.e_bond = s.column_double(12);
    r.e_contact = s.column_double(13);
    r.contacts = s.column_int64(14);
    r.frac_plastic = s.column_double(15);
    r.max_strain = s.column_double(16);
    r.phi_err = s.column_double(17);
    r.phi_points = s.column_is_null(18) ? 0 : s.column_int64(18);
    r.rate = s.column_double(19);
    r.shared_from = s.column_optional_text(20);
    out.push_back(std::move(r));
  }
  return out;
}

Store::WorkDone Store::finished_compactions(std::int64_t campaign_id) {
  Statement s = db_.prepare(
      "SELECT COUNT(*), TOTAL(j.wall_seconds), TOTAL(j.particle_steps) FROM jobs j "
      "JOIN campaign_jobs cj ON cj.job_id = j.id AND cj.campaign_id = ?1 "
      "WHERE j.kind = 'compact' AND j.status = 'done' AND j.wall_seconds > 0 AND j.particle_steps > 0");
  s.bind(1, campaign_id);
  WorkDone w;
  if (s.step()) {
    w.jobs = s.column_int64(0);
    w.wall_seconds = s.column_double(1);
    w.particle_steps = s.column_double(2);
  }
  return w;
}

void Store::rewind_job(std::string_view job_id, std::int64_t step) {
  Transaction t(db_);
  db_.prepare("DELETE FROM timeseries WHERE job_id = ?1 AND step > ?2").bind(1, job_id).bind(2, step).run();
  t.commit();
}

std::int64_t Store::rows_on_grid(std::string_view job_id, std::int64_t step, std::int64_t every) {
  Statement s = db_.prepare("SELECT COUNT(*) FROM timeseries WHERE job_id = ?1 AND step <= ?2 AND step % ?3 = 0");
  s.bind(1, job_id).bind(2, step).bind(3, std::max<std::int64_t>(1, every));
  s.step();
  return s.column_int64(0);
}

void Store::forget_progress(std::string_view job_id, JobStatus status) {
  Transaction t(db_);
  db_.prepare("DELETE FROM timeseries WHERE job_id = ?1").bind(1, job_id).run();
  db_.prepare("DELETE FROM checkpoints WHERE job_id = ?1").bind(1, job_id).run();
  // the files of its trajectory, which the runner deletes (runner.cpp, recompute_lost)
  db_.prepare("DELETE FROM artifacts WHERE job_id = ?1 AND kind IN ('checkpoint', 'target', 'branch', 'ladder')")
      .bind(1, job_id)
      .run();
  db_.prepare("UPDATE jobs SET status = ?2, branched_from = NULL, branch_step = NULL WHERE id = ?1")
      .bind(1, job_id)
      .bind(2, to_string(status))
      .run();
  require_one(db_, job_id, "forget_progress");
  t.commit();
}

// ---------------------------------------------------------------------------
// Measurements, histograms, checkpoints, events

void Store::insert_measurement(const MeasurementRow& m) {
  Transaction t(db_);
  db_.prepare(
         "INSERT OR REPLACE INTO measurements (job_id, target_phi, step, strain, phi, phi_err, phi_points, pressure, "
         "K_P, K_P_err, G_P, G_P_err, nu_P, nu_P_err, frac_plastic, mean_strain, rms_strain, max_strain) "
         "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18)")
      .bind(1, m.job_id)
      .bind(2, m.target_phi)
      .bind(3, m.step)
      .bind(4, m.strain)
      .bind(5, m.phi)
      .bind(6, m.phi_err)
      .bind(7, m.phi_points)
      .bind(8, m.pressure)
      .bind(9, m.K_P)
      .bind(10, m.K_P_err)
      .bind(11, m.G_P)
      .bind(12, m.G_P_err)
      .bind(13, m.nu_P)
      .bind(14, m.nu_P_err)
      .bind(15, m.frac_plastic)
      .bind(16, m.mean_strain)
      .bind(17, m.rms_strain)
      .bind(18, m.max_strain)
      .run();
  t.commit();
}

void Store::insert_histogram(const HistogramRow& h) {
  if (h.edges.size() != h.counts.size() + 1)
    throw std::invalid_argument("insert_histogram: " + std::to_string(h.counts.size()) + " counts need " +
                                std::to_string(h.counts.size() + 1) + " edges, got " + std::to_string(h.edges.size()));
  for (std::size_t b = 0; b < h.counts.size(); ++b)
    if (!(h.edges[b] < h.edges[b + 1])) throw std::invalid_argument("insert_histogram: bin edges must increase");
  Transaction t(db_);
  db_.prepare("DELETE FROM histograms WHERE job_id = ?1 AND target_phi = ?2 AND kind = ?3")
      .bind(1, h.job_id)
      .bind(2, h.target_phi)
      .bind(3, to_string(h.kind))
      .run();
  Statement s = db_.prepare(
      "INSERT INTO histograms (job_id, target_phi, kind, bin_lo, bin_hi, count) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
  s.bind(1, h.job_id).bind(2, h.target_phi).bind(3, to_string(h.kind));
  for (std::size_t b = 0; b < h.counts.size(); ++b)
    s.bind(4, h.edges[b]).bind(5, h.edges[b + 1]).bind(6, h.counts[b]).run();
  t.commit();
}

void Store::insert_checkpoint(const CheckpointRow& c) {
  Transaction t(db_);
  db_.prepare(
         "INSERT OR REPLACE INTO checkpoints (job_id, step, time, strain, max_strain, path, checksum_ok) "
         "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)")
      .bind(1, c.job_id)
      .bind(2, c.step)
      .bind(3, c.time)
      .bind(4, c.strain)
      .bind(5, c.max_strain)
      .bind(6, c.path)
      .bind(7, c.checksum_ok ? 1 : 0)
      .run();
  t.commit();
}

void Store::mark_checkpoint_bad(std::string_view job_id, std::int64_t step) {
  Transaction t(db_);
  db_.prepare("UPDATE checkpoints SET checksum_ok = 0 WHERE job_id = ?1 AND step = ?2")
      .bind(1, job_id)
      .bind(2, step)
      .run();
  t.commit();
}

std::vector<CheckpointRow> Store::checkpoints(std::string_view job_id) {
  std::vector<CheckpointRow> out;
  Statement s = db_.prepare(
      "SELECT step, time, strain, max_strain, path, checksum_ok FROM checkpoints WHERE job_id = ?1 ORDER BY step DESC");
  s.bind(1, job_id);
  while (s.step())
    out.push_back({std::string(job_id), s.column_int64(0), s.column_double(1), s.column_double(2), s.column_double(3),
                   s.column_text(4), s.column_int64(5) != 0});
  return out;
}

// ---------------------------------------------------------------------------
// Artifacts

FileDigest file_checksum(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error(p.string() + ": cannot open the file to checksum it");
  std::uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a 64 offset basis
  std::vector<char> buf(std::size_t(1) << 20);
  std::int64_t size = 0;
  while (in) {
    in.read(buf.data(), std::streamsize(buf.size()));
    const std::streamsize n = in.gcount();
    for (std::streamsize k = 0; k < n; ++k) {
      h ^= std::uint8_t(buf[std::size_t(k)]);
      h *= 0x100000001b3ull;  // FNV-1a 64 prime
    }
    size += n;
  }
  if (in.bad()) throw std::runtime_error(p.string() + ": read error while checksumming it");
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return {size, std::string("fnv1a64:") + hex};
}

ArtifactRow describe_artifact(ArtifactKind kind, const std::string& job_id, const std::filesystem::path& p,
                              double target_phi, std::optional<std::int64_t> step) {
  ArtifactRow a;
  a.kind = kind;
  a.job_id = job_id;
  a.target_phi = target_phi;
  a.step = step;
  a.path = std::filesystem::absolute(p).string();
  const FileDigest d = file_checksum(p);
  a.size = d.size;
  a.checksum = d.checksum;
  return a;
}

namespace {
namespace fs = std::filesystem;
// The database's directory, canonical; empty for an in-memory database.
fs::path db_dir(const Database& db) {
  if (db.path().empty() || db.path() == ":memory:") return {};
  return fs::weakly_canonical(fs::absolute(db.path())).parent_path();
}
// How a path is stored: relative to `dir` when below it, else absolute.
std::string stored_path(const fs::path& dir, const std::string& path) {
  const fs::path p = fs::weakly_canonical(fs::absolute(path));
  if (dir.empty()) return p.string();
  const fs::path rel = p.lexically_relative(dir);
  if (rel.empty() || *rel.begin() == "..") return p.string();
  return rel.string();
}
}  // namespace

void Store::insert_artifact(const ArtifactRow& a) {
  Transaction t(db_);
  db_.prepare(
         "INSERT OR REPLACE INTO artifacts (path, kind, job_id, target_phi, step, size, checksum, program_version) "
         "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)")
      .bind(1, stored_path(db_dir(db_), a.path))
      .bind(2, to_string(a.kind))
      .bind(3, a.job_id)
      .bind(4, a.target_phi)
      .bind(5, a.step)
      .bind(6, a.size)
      .bind(7, a.checksum)
      .bind(8, gp::version_string())
      .run();
  t.commit();
}

void Store::remove_artifact(const std::string& path) {
  Transaction t(db_);
  db_.prepare("DELETE FROM artifacts WHERE path = ?1").bind(1, stored_path(db_dir(db_), path)).run();
  t.commit();
}

std::vector<ArtifactRow> Store::artifacts(std::string_view job_id, std::optional<ArtifactKind> kind) {
  std::vector<ArtifactRow> out;
  if (!has_column("artifacts", "path")) return out;  // schema < 3, opened read-only
  Statement s = db_.prepare(
      "SELECT kind, job_id, target_phi, step, path, size, checksum, program_version FROM artifacts "
      "WHERE (?1 IS NULL OR job_id = ?1) AND (?2 IS NULL OR kind = ?2) ORDER BY kind, step, path");
  if (!job_id.empty()) s.bind(1, job_id);
  else s.bind(1, nullptr);
  if (kind) s.bind(2, to_string(*kind));
  else s.bind(2, nullptr);
  while (s.step()) {
    ArtifactRow a;
    a.kind = artifact_kind_from(s.column_text(0));
    a.job_id = s.column_text(1);
    a.target_phi = s.column_is_null(2) ? NAN : s.column_double(2);
    a.step = opt_int(s, 3);
    a.path = s.column_text(4);
    a.size = s.column_int64(5);
    a.checksum = s.column_text(6);
    a.program_version = s.column_text(7);
    out.push_back(std::move(a));
  }
  return out;
}

std::filesystem::path Store::resolve_artifact(const std::string& stored) const {
  const fs::path p(stored);
  if (p.is_absolute()) return p;
  return fs::absolute(db_.path()).parent_path() / p;
}

bool Store::has_column(std::string_view table, std::string_view column) {
  return gp::store::table_has_column(db_, table, column);
}

void Store::log_event(Level level, std::string_view message, std::optional<std::string_view> job_id) {
  Transaction t(db_);
  db_.prepare("INSERT INTO events (job_id, level, message) VALUES (?1, ?2, ?3)")
      .bind(1, job_id)
      .bind(2, level_names[int(level)])
      .bind(3, message)
      .run();
  t.commit();
}

std::vector<EventRow> Store::events(std::optional<std::string_view> job_id) {
  std::vector<EventRow> out;
  Statement s = db_.prepare(job_id ? "SELECT id, time, job_id, level, message FROM events WHERE job_id = ?1 ORDER BY id"
                                   : "SELECT id, time, job_id, level, message FROM events ORDER BY id");
  if (job_id) s.bind(1, *job_id);
  while (s.step())
    out.push_back({s.column_int64(0), s.column_text(1), s.column_optional_text(2), s.column_text(3), s.column_text(4)});
  return out;
}

// ---------------------------------------------------------------------------
// Free-form queries

QueryResult Store::query(std::string_view sql) {
  Statement s = db_.prepare(sql);
  if (!s.read_only())
    throw SqlError("sqlite: query refused, it would change the database [SQL: " + std::string(sql) + "]",
                   SQLITE_READONLY);
  QueryResult r;
  for (int i = 0; i < s.column_count(); ++i) r.columns.push_back(s.column_name(i));
  while (s.step()) {
    std::vector<Cell> row(r.columns.size());
    for (int i = 0; i < int(row.size()); ++i) {
      switch (s.column_type(i)) {
        case SQLITE_NULL: break;
        case SQLITE_INTEGER: row[i] = {Cell::integer, std::to_string(s.column_int64(i))}; break;
        case SQLITE_FLOAT: {
          char buf[40];
          auto [end, ec] = std::to_chars(buf, buf + sizeof buf, s.column_double(i));
          row[i] = {Cell::real, std::string(buf, end)};
          break;
        }
        case SQLITE_TEXT: row[i] = {Cell::text, s.column_text(i)}; break;
        default: row[i] = {Cell::blob, s.column_text(i)}; break;
      }
    }
    r.rows.push_back(std::move(row));
  }
  return r;
}

}  // namespace gp::store
