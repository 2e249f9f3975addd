#pragma once
// The results store: what the runner and the CLI may do with the results
// database (schemas/results.sql), and nothing else. Each call is one
// transaction, so a kill at any moment leaves the database as it was before
// or after the call, never in between.
//
// Resume protocol for a compaction job (so that the rows of a resumed job
// equal those of an uninterrupted one): append the time series up to a step
// BEFORE writing the checkpoint of that step; on resume from the checkpoint
// at step s, call rewind_job(id, s) (drops the rows after s), then go on
// appending. append_timeseries refuses a step that already exists.
//
// The plan (issue 25): a campaign's current plan is its rows in
// campaign_jobs. A job is current while some campaign's plan holds it;
// retire_jobs takes jobs out of a campaign's plan, and a job no plan holds
// is retired: its rows stay in the tables (a later plan that holds it again
// reuses them) but the views of schemas/results.sql, current_jobs and
// `grainpress status` leave it out, and the runner never runs it.
//
// Schema versions (issue 23): a read-write open upgrades an older database
// in place before applying schemas/results.sql (columns a CREATE TABLE IF
// NOT EXISTS cannot add: version 2's timeseries.phi_err and phi_points, by
// ALTER TABLE ADD COLUMN, NULL in the rows there were). A read-only open
// changes nothing; timeseries() then reads those columns as not known.
// Version 3 the same way: jobs.program_version (NULL in older rows) and the
// artifacts table (artifacts() of a read-only older database: none).
// Version 4: jobs.canonical, moved out of params, whose JSON is rewritten
// from it, nested (params_json.hpp); a row whose string is not of the
// canonical grammar keeps the rest of its params.
// Version 5 (the adaptive rate schedule) the same way: timeseries.rate (NULL
// in older rows; timeseries() of a read-only older database: not known).
//
// The artifacts (issue 23): every file a job writes is recorded through its
// ResultSink right after it is written (campaign/run/sink.hpp,
// record_artifact), with its size and checksum; paths below the database's
// directory are stored relative to it (a database and work directory moved
// or copied together stay consistent; resolve_artifact), others absolute (a
// relative path climbing out with ".." would break when the database moves
// alone). Paths are made relative here, on the rank that owns the database.
//
// A vanished file (issue 25): every transaction first checks that the path
// still names the file opened (Database::check_file), so a database deleted
// or replaced under a run stops it with DatabaseLost instead of committing
// into an unlinked inode. finish_job folds the WAL into the main file.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "campaign/store/database.hpp"

namespace gp::store {

enum class JobKind { build, compact, measure };
enum class JobStatus { pending, running, interrupted, done, failed, waiting };
std::string_view to_string(JobKind k);
std::string_view to_string(JobStatus s);
JobKind job_kind_from(std::string_view s);      // throws std::invalid_argument
JobStatus job_status_from(std::string_view s);  // throws std::invalid_argument

struct CampaignRow {
  std::string name;  // unique; submitting a campaign of the same name updates file and spec
  std::string file;  // path of the YAML file
  std::string spec;  // its full text
};

// What the planner knows about a job.
struct JobRow {
  std::string id;  // hash of `canonical`
  std::int64_t campaign_id = 0;
  JobKind kind = JobKind::compact;
  std::optional<std::string> parent_id;
  std::string params;           // the parameters as nested JSON (params_json.hpp), variant, target_phi
  std::optional<double> eps_p;  // plastic yield strain
  std::optional<std::int64_t> seed;
  JobStatus status = JobStatus::pending;  // initial status (pending, or waiting for a branch point)
  std::string canonical;                  // the canonical string the id hashes (insert only; read with job_canonical)
};

// A job as stored, with its progress.
struct JobInfo {
  JobRow row;
  JobStatus status = JobStatus::pending;
  std::int64_t attempts = 0;
  std::optional<std::string> error, host, started, finished;
  std::optional<std::int64_t> rank;
  double wall_seconds = 0;          // s, summed over attempts
  std::int64_t particle_steps = 0;  // summed over attempts
  std::optional<std::string> branched_from;
  std::optional<std::int64_t> branch_step;
};

// One sample of a compaction. Units: see schemas/results.sql. NaN = not measured (NULL).
struct TimeseriesRow {
  std::int64_t step = 0;
  double time = 0;                                  // tau
  double strain = 0;                                // per-edge true strain
  double phi = 0;                                   // packing fraction (NaN if not measured at this step)
  double pressure = 0;                              // k/d
  double p[6] = {};                                 // pressure tensor xx yy zz xy xz yz, k/d
  double e_kinetic = 0, e_bond = 0, e_contact = 0;  // k d^2
  std::int64_t contacts = 0;
  double frac_plastic = 0;
  double max_strain = 0;        // largest |bond strain| at this step
  double phi_err = NAN;         // standard error of phi (NaN: not known, NULL)
  std::int64_t phi_points = 0;  // Monte Carlo points behind phi (0: not known, NULL)
  double rate = NAN;            // per-edge true strain rate of the step after the row, 1/tau (NaN: not known, NULL)
  // NULL unless copied from another job by copy_timeseries (read back only)
  std::optional<std::string> shared_from;
};

struct MeasurementRow {
  std::string job_id;
  double target_phi = 0;
  std::optional<std::int64_t> step;
  double strain = NAN, phi = NAN, phi_err = NAN;
  std::optional<std::int64_t> phi_points;
  double pressure = NAN;                                                                  // k/d
  double K_P = NAN, K_P_err = NAN, G_P = NAN, G_P_err = NAN, nu_P = NAN, nu_P_err = NAN;  // k/d
  double frac_plastic = NAN, mean_strain = NAN, rms_strain = NAN, max_strain = NAN;
};

enum class HistogramKind { compression, tension, linear };
std::string_view to_string(HistogramKind k);

// Bins [edges[b], edges[b+1]) with counts[b]; edges.size() == counts.size() + 1.
struct HistogramRow {
  std::string job_id;
  double target_phi = 0;
  HistogramKind kind = HistogramKind::linear;
  std::vector<double> edges;
  std::vector<std::int64_t> counts;
};

struct CheckpointRow {
  std::string job_id;
  std::int64_t step = 0;
  double time = NAN, strain = NAN;
  double max_strain = NAN;  // running max of |bond strain| over the history (issue 7)
  std::string path;
  bool checksum_ok = true;
};

// A file a run wrote (schemas/results.sql, artifacts): the database is the
// index of them, so the tools find them wherever the database is.
enum class ArtifactKind { scene, checkpoint, target, snapshot, branch, ladder };
std::string_view to_string(ArtifactKind k);
ArtifactKind artifact_kind_from(std::string_view s);  // throws std::invalid_argument

struct ArtifactRow {
  ArtifactKind kind = ArtifactKind::checkpoint;
  std::string job_id;                // the job whose id names the file (schemas/results.sql)
  double target_phi = NAN;           // target and snapshot; NaN (NULL) otherwise
  std::optional<std::int64_t> step;  // step of the saved state, if known
  // insert_artifact: the file as the writer names it (absolute, or relative to
  // the current directory); artifacts(): as stored, relative to the
  // database's directory when the file is below it, else absolute.
  std::string path;
  std::int64_t size = 0;        // bytes
  std::string checksum;         // file_checksum()
  std::string program_version;  // read back only (insert_artifact records this build's)
};

// "fnv1a64:" and 16 hex digits: FNV-1a (64 bit) over the file's bytes, read
// in 1 MiB blocks, and the size in bytes. Costs one read of the file (just
// written: from the page cache) at about 1 GB/s, i.e. ~0.1 s for a 100 MB
// checkpoint. Throws std::runtime_error naming the file if it cannot be read.
struct FileDigest {
  std::int64_t size = 0;
  std::string checksum;
};
FileDigest file_checksum(const std::filesystem::path& p);
// The row for a file just written, with its size and checksum (file_checksum).
ArtifactRow describe_artifact(ArtifactKind kind, const std::string& job_id, const std::filesystem::path& p,
                              double target_phi = NAN, std::optional<std::int64_t> step = std::nullopt);

enum class Level { debug, info, warn, error };

struct EventRow {
  std::int64_t id = 0;
  std::string time;
  std::optional<std::string> job_id;
  std::string level;
  std::string message;
};

// Result of a free-form query: column names and rows of cells; a cell keeps
// SQLite's type so that JSON can tell numbers from text (campaign/cli/format.hpp
// prints it as CSV, JSON or a table).
struct Cell {
  enum Type { null, integer, real, text, blob } type = null;
  std::string value;  // integers in decimal, reals in the shortest form that reads back to the same bits
};
struct QueryResult {
  std::vector<std::string> columns;
  std::vector<std::vector<Cell>> rows;
};

class Store {
 public:
  // Opens (creating if needed) and applies the schema; read_only for status/query.
  static Store open(const std::string& path, OpenMode mode = OpenMode::read_write_create);

  // Inserts the campaign or, if one of that name exists, updates file and
  // spec; returns its id.
  std::int64_t upsert_campaign(const CampaignRow& c);
  std::optional<std::int64_t> campaign_id(std::string_view name);
  // The jobs in a campaign's plan (campaign_jobs), ordered by creation.
  std::vector<JobInfo> campaign_jobs(std::int64_t campaign_id);
  // Jobs that some campaign's plan holds (not retired), ordered by creation.
  std::vector<JobInfo> current_jobs();
  // Takes the jobs out of the campaign's plan, in one transaction; a job no
  // plan holds any more is retired: if it was running (left so by a kill)
  // it becomes interrupted, a waiting one pending, so none stays running.
  // Logs an event per job. Returns how many jobs are now retired.
  std::int64_t retire_jobs(std::int64_t campaign_id, std::span<const std::string> ids);

  // Inserts the job unless a job with its id exists (then it is reused as it
  // is: status, attempts and results are kept), and links it to
  // row.campaign_id either way. Returns true if it was inserted. Throws
  // std::logic_error if the existing job has another kind or another
  // canonical string (the id must be the hash of it); params (with the
  // variant's position) is kept as first stored.
  bool insert_job_if_absent(const JobRow& row);
  std::optional<JobInfo> job(std::string_view id);
  // The canonical string of a stored job (what its id hashes); empty if
  // unknown. Of a read-only database of schema 3 or older: params.canonical.
  std::string job_canonical(std::string_view id);
  std::vector<JobInfo> jobs_with_status(std::span<const JobStatus> statuses);
  std::vector<JobInfo> jobs_with_status(std::initializer_list<JobStatus> statuses) {
    return jobs_with_status(std::span<const JobStatus>(statuses.begin(), statuses.size()));
  }
  std::vector<JobInfo> all_jobs();
  // The work of a campaign's compaction jobs that are done (in its plan,
  // campaign_jobs), with wall_seconds and particle_steps both > 0: how many,
  // and their sums. What `grainpress plan` calibrates its cost with.
  struct WorkDone {
    std::int64_t jobs = 0;
    double wall_seconds = 0;
    double particle_steps = 0;
  };
  WorkDone finished_compactions(std::int64_t campaign_id);

  // Status changes; each throws if the job does not exist.
  void set_job_status(std::string_view id, JobStatus s, std::string_view error = {});
  // running: attempts + 1, host, rank, started = now, finished and error
  // cleared, program_version = gp::version_string() (finish_job sets it too).
  void start_job(std::string_view id, std::string_view host, int rank);
  // done / failed / interrupted: finished = now, adds wall seconds and
  // particle-steps; then folds the WAL into the main file (a passive checkpoint).
  void finish_job(std::string_view id, JobStatus s, double wall_seconds, std::int64_t particle_steps,
                  std::string_view error = {});
  // Issue 7: the job starts from `from_job`'s checkpoint at `step`.
  void set_branch(std::string_view id, std::string_view from_job, std::int64_t step);
  // Shared trajectories: a waiting branch becomes pending, recording its
  // trunk and branch step (step < 0: no shared state, it runs from step 0).
  // A job that is not waiting is left alone. Returns true if it changed.
  bool release_branch(std::string_view id, std::string_view trunk, std::int64_t step);
  // A branch starting from its trunk's state at `step`: in one transaction,
  // drops the branch's rows, copies the trunk's rows with step <= `step`
  // (marked shared_from) and records the branch. Returns the rows copied.
  std::int64_t share_trunk_rows(std::string_view trunk, std::string_view branch, std::int64_t step);

  // Time series, all rows in one transaction; a step already stored is an error.
  void append_timeseries(std::string_view job_id, std::span<const TimeseriesRow> rows);
  // Copies from_job's rows with step <= up_to_step to to_job, marked
  // shared_from (the original job, also for rows that were copies already).
  // Returns the number of rows copied.
  std::int64_t copy_timeseries(std::string_view from_job, std::string_view to_job, std::int64_t up_to_step);
  std::vector<TimeseriesRow> timeseries(std::string_view job_id);
  // Resume: drops the job's time series rows after `step` (see top of file).
  void rewind_job(std::string_view job_id, std::int64_t step);
  // How many of the rows a compaction takes (step 0 and every `every`
  // steps) up to `step` are stored: (step / every) + 1 if none is missing.
  std::int64_t rows_on_grid(std::string_view job_id, std::int64_t step, std::int64_t every);
  // Recompute from step 0: drops the job's time series, checkpoint rows,
  // branch record and the artifacts rows of its checkpoints, target, branch
  // and ladder states (the runner deletes those files), sets its status to `status` (pending, or waiting for a
  // branch), in one transaction. Attempts and timings are kept.
  void forget_progress(std::string_view job_id, JobStatus status);

  // Replaces an earlier measurement of the same job and target.
  void insert_measurement(const MeasurementRow& m);
  // Replaces earlier bins of the same job, target and kind.
  void insert_histogram(const HistogramRow& h);
  // Records (or re-records) a checkpoint file; mark_checkpoint_bad when a read rejects it.
  void insert_checkpoint(const CheckpointRow& c);
  void mark_checkpoint_bad(std::string_view job_id, std::int64_t step);
  std::vector<CheckpointRow> checkpoints(std::string_view job_id);  // newest first

  // Records (or re-records: the path is the key) a file a run wrote; the
  // path is stored relative to the database's directory when the file is
  // below it (so a database moved with its work directory still finds
  // them), else absolute.
  void insert_artifact(const ArtifactRow& a);
  // Forgets a file that was deleted (a pruned checkpoint); path as given to insert_artifact.
  void remove_artifact(const std::string& path);
  // Rows of a job (every job if empty), of one kind if given, by kind, then step, then path.
  // A database without the table (schema < 3, read-only) has none.
  std::vector<ArtifactRow> artifacts(std::string_view job_id = {}, std::optional<ArtifactKind> kind = std::nullopt);
  // A stored artifact path as a path to open: relative ones against the database's directory.
  std::filesystem::path resolve_artifact(const std::string& stored) const;
  // Whether a table (or view) has a column: readers of an older database opened read-only.
  bool has_column(std::string_view table, std::string_view column);

  void log_event(Level level, std::string_view message, std::optional<std::string_view> job_id = std::nullopt);
  std::vector<EventRow> events(std::optional<std::string_view> job_id = std::nullopt);

  // One read-only statement (`grainpress query`); a statement that would
  // write is refused.
  QueryResult query(std::string_view sql);

  Database& database() { return db_; }

 private:
  explicit Store(Database db) : db_(std::move(db)) {}
  Database db_;
};

}  // namespace gp::store
