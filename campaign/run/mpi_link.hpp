#pragma once
// The messages between rank 0 (scheduler, owns the database) and the worker
// ranks of `mpirun -np N grainpress run FILE`.
//
//   worker -> 0   tag_ready    (empty)                 I am idle
//   0 -> worker   tag_job      job id                  run it (rank 0 has marked it running)
//   0 -> worker   tag_stop     (empty)                 no more work: leave
//   worker -> 0   tag_sink     one ResultSink call     commit it ...
//   0 -> worker   tag_ack      error text (empty: ok)  ... done (the worker waits for this)
//   worker -> 0   tag_done     id, status, wall s, particle-steps, error
//
// A trunk of shared trajectories releases its branches with sink calls
// (release_branch), so rank 0 learns of a branch point while the trunk
// still runs and hands the branch to the next idle rank. A file a worker
// writes is recorded the same way (insert_artifact, its path absolute as
// the worker sees it: rank 0 makes it relative to the database's directory;
// the ranks share the file system).
//
// A sink call is serialised as bytes: an op code, then its fields in order
// (integers and doubles in the machine's own representation: the ranks of
// one run share an architecture; strings as length + bytes). Rows arrive
// whole or not at all, and the worker writes a checkpoint only after the
// rows before it are acknowledged, so a kill of either side leaves the
// database and the checkpoints consistent.
#include <mpi.h>

#include <cstdint>
#include <string>
#include <vector>

#include "campaign/run/sink.hpp"

namespace gp::run {

enum MpiTag : int { tag_ready = 1, tag_job, tag_stop, tag_sink, tag_ack, tag_done };

// Sends each call to rank 0 and blocks until it is committed; throws
// std::runtime_error with rank 0's message if the commit failed.
class MpiSink final : public ResultSink {
 public:
  void append_timeseries(const std::string& job, std::span<const store::TimeseriesRow> rows) override;
  void rewind_job(const std::string& job, std::int64_t step) override;
  void insert_checkpoint(const store::CheckpointRow& c) override;
  void mark_checkpoint_bad(const std::string& job, std::int64_t step) override;
  void insert_measurement(const store::MeasurementRow& m) override;
  void insert_histogram(const store::HistogramRow& h) override;
  void log_event(store::Level level, const std::string& message, const std::string& job) override;
  void release_branch(const std::string& branch, const std::string& trunk, std::int64_t step) override;
  void share_trunk_rows(const std::string& trunk, const std::string& branch, std::int64_t step) override;
  void insert_artifact(const store::ArtifactRow& a) override;
  void remove_artifact(const std::string& path) override;

 private:
  void call(const std::vector<char>& msg);
};

// Rank 0: applies one serialised sink call to the store (throws on failure).
void apply_sink_call(const std::vector<char>& msg, ResultSink& local);
// The bytes MpiSink sends for insert_artifact / remove_artifact (what
// apply_sink_call decodes): for tests of the encoding without MPI.
std::vector<char> encode_insert_artifact(const store::ArtifactRow& a);
std::vector<char> encode_remove_artifact(const std::string& path);

// The communicators of the messages to rank 0 (ready, sink, done) and from
// it (job, stop, ack); both MPI_COMM_WORLD unless set. Rank groups whose
// rank 0 both schedules and runs jobs (runner.hpp) set two duplicates of
// the world, so that rank 0's scheduler and its worker, two threads, never
// receive each other's messages to rank 0.
void set_link(MPI_Comm to_rank0, MPI_Comm from_rank0);

// Point-to-point helpers (bytes, on the communicators above).
void mpi_send(int dest, int tag, const std::vector<char>& bytes);
void mpi_send(int dest, int tag, const std::string& s);
// Receives one message of `tag` (any tag if < 0) from `source` (any if < 0).
// Waits without spinning a core: probes, then sleeps up to 2 ms between
// probes (mpi_link.cpp), since Open MPI's blocking receive busy-polls.
std::vector<char> mpi_recv(int source, int tag, int* from = nullptr, int* got_tag = nullptr);

// Job completion report.
struct DoneMsg {
  std::string id;
  std::string status;
  double wall_seconds = 0;
  std::int64_t particle_steps = 0;
  std::string error;
};
std::vector<char> encode(const DoneMsg& d);
DoneMsg decode_done(const std::vector<char>& b);

}  // namespace gp::run
