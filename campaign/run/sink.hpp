#pragma once
// Where a running job sends what it produces. One rank owns the database
// (issue 4): a job on that rank writes through LocalSink; a job on another
// MPI rank writes through MpiSink (campaign/run/mpi_link.hpp), which ships
// each call to rank 0 and waits for its commit. Every call is synchronous:
// when it returns the rows are committed, so a checkpoint written after it
// never runs ahead of the database (the resume protocol of store.hpp).
//
// Files (issue 23): a job records each file it writes and keeps through
// record_artifact right after writing it (size and checksum computed here,
// on the writer's rank, from the file itself), and forgets the checkpoints
// it prunes through remove_artifact: the database is the index of what a
// run wrote (store.hpp, the artifacts).
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "campaign/store/store.hpp"

namespace gp::run {

class ResultSink {
 public:
  virtual ~ResultSink() = default;
  virtual void append_timeseries(const std::string& job, std::span<const store::TimeseriesRow> rows) = 0;
  virtual void rewind_job(const std::string& job, std::int64_t step) = 0;
  virtual void insert_checkpoint(const store::CheckpointRow& c) = 0;
  virtual void mark_checkpoint_bad(const std::string& job, std::int64_t step) = 0;
  virtual void insert_measurement(const store::MeasurementRow& m) = 0;
  virtual void insert_histogram(const store::HistogramRow& h) = 0;
  virtual void log_event(store::Level level, const std::string& message, const std::string& job) = 0;
  // Shared trajectories (store.hpp: release_branch, share_trunk_rows).
  virtual void release_branch(const std::string& branch, const std::string& trunk, std::int64_t step) = 0;
  virtual void share_trunk_rows(const std::string& trunk, const std::string& branch, std::int64_t step) = 0;
  // Files a run wrote (store.hpp: insert_artifact, remove_artifact).
  virtual void insert_artifact(const store::ArtifactRow& a) = 0;
  virtual void remove_artifact(const std::string& path) = 0;
};

// Records the file just written at `p` (store::describe_artifact: its size and checksum).
inline void record_artifact(ResultSink& sink, store::ArtifactKind kind, const std::string& job_id,
                            const std::filesystem::path& p, double target_phi = NAN,
                            std::optional<std::int64_t> step = std::nullopt) {
  sink.insert_artifact(store::describe_artifact(kind, job_id, p, target_phi, step));
}

// The sink of a group's ranks other than its leader (jobs.hpp, JobGroup):
// they compute what the leader computes and store nothing.
class NullSink final : public ResultSink {
 public:
  void append_timeseries(const std::string&, std::span<const store::TimeseriesRow>) override {}
  void rewind_job(const std::string&, std::int64_t) override {}
  void insert_checkpoint(const store::CheckpointRow&) override {}
  void mark_checkpoint_bad(const std::string&, std::int64_t) override {}
  void insert_measurement(const store::MeasurementRow&) override {}
  void insert_histogram(const store::HistogramRow&) override {}
  void log_event(store::Level, const std::string&, const std::string&) override {}
  void release_branch(const std::string&, const std::string&, std::int64_t) override {}
  void share_trunk_rows(const std::string&, const std::string&, std::int64_t) override {}
  void insert_artifact(const store::ArtifactRow&) override {}
  void remove_artifact(const std::string&) override {}
};

class LocalSink final : public ResultSink {
 public:
  explicit LocalSink(store::Store& s) : s_(s) {}
  void append_timeseries(const std::string& job, std::span<const store::TimeseriesRow> rows) override {
    if (!rows.empty()) s_.append_timeseries(job, rows);
  }
  void rewind_job(const std::string& job, std::int64_t step) override { s_.rewind_job(job, step); }
  void insert_checkpoint(const store::CheckpointRow& c) override { s_.insert_checkpoint(c); }
  void mark_checkpoint_bad(const std::string& job, std::int64_t step) override { s_.mark_checkpoint_bad(job, step); }
  void insert_measurement(const store::MeasurementRow& m) override { s_.insert_measurement(m); }
  void insert_histogram(const store::HistogramRow& h) override { s_.insert_histogram(h); }
  void log_event(store::Level level, const std::string& message, const std::string& job) override {
    if (job.empty()) s_.log_event(level, message);
    else s_.log_event(level, message, std::string_view(job));
  }
  void release_branch(const std::string& branch, const std::string& trunk, std::int64_t step) override {
    s_.release_branch(branch, trunk, step);
  }
  void share_trunk_rows(const std::string& trunk, const std::string& branch, std::int64_t step) override {
    s_.share_trunk_rows(trunk, branch, step);
  }
  void insert_artifact(const store::ArtifactRow& a) override { s_.insert_artifact(a); }
  void remove_artifact(const std::string& path) override { s_.remove_artifact(path); }

 private:
  store::Store& s_;
};

}  // namespace gp::run
