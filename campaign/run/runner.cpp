// The runner and scheduler (decisions at the top of runner.hpp).
#include "campaign/run/runner.hpp"

#include <mpi.h>
#include <omp.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "campaign/plan/plan.hpp"
#include "campaign/run/jobs.hpp"
#include "campaign/run/log.hpp"
#include "campaign/run/mpi_link.hpp"
#include "campaign/run/signals.hpp"
#include "campaign/spec/load_campaign.hpp"
#include "campaign/store/store.hpp"

namespace gp::run {

namespace fs = std::filesystem;
using campaign::PlannedJob;
using store::JobStatus;

std::string default_workdir(const std::string& name) { return (fs::path("grainpress-work") / name).string(); }
std::string default_db(const std::string& workdir) { return (fs::path(workdir) / "results.sqlite").string(); }

namespace {

bool launched_by_mpi() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
}

std::string hostname() {
  char buf[256] = {};
  gethostname(buf, sizeof buf - 1);
  return buf;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Rank 0's view of the campaign: the plan, the store, who may run next.
struct Scheduler {
  const campaign::Plan& plan;
  store::Store& db;
  std::set<std::string> attempted;  // failed jobs are retried once per run
  std::set<std::string> assigned;   // running now (MPI)
  bool any_failed = false;
  bool interrupted = false;

  // A waiting branch runs from step 0 when no trunk will release it: none
  // planned (sharing switched off), or its trunk is done or failed in this
  // run without having released it.
  bool trunk_gone(const PlannedJob& j, std::map<std::string, JobStatus>& st) const {
    if (j.trunk.empty()) return true;
    if (assigned.count(j.trunk)) return false;
    return st[j.trunk] == JobStatus::done || attempted.count(j.trunk) > 0;
  }

  // The next job that may start, or nullptr.
  const PlannedJob* next() {
    std::map<std::string, JobStatus> st;
    for (const store::JobInfo& j : db.all_jobs()) st[j.row.id] = j.status;
    for (const PlannedJob& j : plan.jobs) {
      if (assigned.count(j.id) || attempted.count(j.id)) continue;
      const JobStatus s = st[j.id];
      if (s == JobStatus::done) continue;
      if (s == JobStatus::waiting && !trunk_gone(j, st)) continue;
      if (!j.parent.empty() && st[j.parent] != JobStatus::done) continue;
      return &j;
    }
    return nullptr;
  }
  void started(const PlannedJob& j, int rank) {
    db.start_job(j.id, hostname(), rank);
    attempted.insert(j.id);
    assigned.insert(j.id);
  }
  void finished(const std::string& id, JobStatus s, double wall, std::int64_t ps, const std::string& error) {
    db.finish_job(id, s, wall, ps, error);
    assigned.erase(id);
    if (s == JobStatus::failed) {
      any_failed = true;
      db.log_event(store::Level::error, error, std::string_view(id));
      logger()->error("job {} failed: {}", id, error);
    }
    if (s == JobStatus::interrupted) interrupted = true;
  }
  int exit_code() const { return interrupted ? exit_interrupted : any_failed ? 1 : 0; }
};

void register_jobs(store::Store& db, const campaign::CampaignSpec& c, const campaign::Plan& plan) {
  const std::int64_t cid = db.upsert_campaign({c.name, c.file, read_text(c.file)});
  for (const PlannedJob& j : plan.jobs) db.insert_job_if_absent(campaign::job_row(j, cid));
}

JobOutcome timed_run(const JobContext& ctx, const PlannedJob& j, double* wall) {
  const auto t0 = std::chrono::steady_clock::now();
  logger()->info("[{} r{}] {} job started", j.id, ctx.rank, store::to_string(j.kind));
  JobOutcome o = run_job(ctx, j);
  *wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  logger()->info("[{} r{}] {} in {:.1f} s", j.id, ctx.rank, store::to_string(o.status), *wall);
  return o;
}

// One process (or a one-rank MPI run): rank 0 runs every job itself.
int run_serial(const campaign::CampaignSpec& c, const campaign::Plan& plan, store::Store& db, const fs::path& workdir) {
  Scheduler sch{plan, db, {}, {}};
  LocalSink sink(db);
  JobContext ctx{&c, &plan, workdir, &sink, stop_flag(), 0};
  while (*stop_flag() == 0) {
    const PlannedJob* j = sch.next();
    if (!j) break;
    sch.started(*j, 0);
    double wall = 0;
    const JobOutcome o = timed_run(ctx, *j, &wall);
    sch.finished(j->id, o.status, wall, o.particle_steps, o.error);
  }
  if (*stop_flag() != 0) sch.interrupted = true;
  return sch.exit_code();
}

// Rank 0 of an N > 1 run: hands out jobs, commits what workers send.
int run_scheduler(const campaign::Plan& plan, store::Store& db, int size) {
  Scheduler sch{plan, db, {}, {}};
  LocalSink sink(db);
  std::deque<int> idle;
  int active = size - 1;  // workers not yet told to stop
  std::map<int, std::string> running;
  auto dispatch = [&] {
    while (!idle.empty()) {
      const PlannedJob* j = *stop_flag() == 0 ? sch.next() : nullptr;
      if (j) {
        const int w = idle.front();
        idle.pop_front();
        sch.started(*j, w);
        running[w] = j->id;
        mpi_send(w, tag_job, j->id);
      } else if (running.empty()) {
        for (int w : idle) mpi_send(w, tag_stop, std::string());
        active -= int(idle.size());
        idle.clear();
      } else {
        break;  // wait for a running job: its children may become ready
      }
    }
  };
  while (active > 0) {
    int from = 0, tag = 0;
    const std::vector<char> msg = mpi_recv(-1, -1, &from, &tag);
    if (tag == tag_ready) {
      idle.push_back(from);
    } else if (tag == tag_sink) {
      std::string err;
      try {
        apply_sink_call(msg, sink);
      } catch (const std::exception& e) {
        err = e.what();
        if (err.empty()) err = "unknown error";
      }
      mpi_send(from, tag_ack, err);
    } else if (tag == tag_done) {
      const DoneMsg d = decode_done(msg);
      sch.finished(d.id, store::job_status_from(d.status), d.wall_seconds, d.particle_steps, d.error);
      running.erase(from);
      idle.push_back(from);
    }
    dispatch();
  }
  if (*stop_flag() != 0) sch.interrupted = true;
  return sch.exit_code();
}

// Ranks 1..N-1.
void run_worker(const campaign::CampaignSpec& c, const campaign::Plan& plan, const fs::path& workdir, int rank) {
  MpiSink sink;
  JobContext ctx{&c, &plan, workdir, &sink, stop_flag(), rank};
  mpi_send(0, tag_ready, std::string());
  for (;;) {
    int tag = 0;
    const std::vector<char> msg = mpi_recv(0, -1, nullptr, &tag);
    if (tag == tag_stop) return;
    if (tag != tag_job) continue;
    const std::string id(msg.begin(), msg.end());
    const PlannedJob* j = plan.find(id);
    DoneMsg d;
    d.id = id;
    if (!j) {
      d.status = "failed";
      d.error = "rank " + std::to_string(rank) + " does not know job " + id + " (different campaign file?)";
    } else {
      const JobOutcome o = timed_run(ctx, *j, &d.wall_seconds);
      d.status = std::string(store::to_string(o.status));
      d.particle_steps = o.particle_steps;
      d.error = o.error;
    }
    mpi_send(0, tag_done, encode(d));
  }
}

}  // namespace

int run_campaign(const RunOptions& o) {
  const bool mpi = launched_by_mpi();
  int rank = 0, size = 1;
  if (mpi) {
    MPI_Init(nullptr, nullptr);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
  }
  if (o.threads > 0) omp_set_num_threads(o.threads);
  else if (mpi) omp_set_num_threads(1);
  install_signal_handlers();
  int rc = 0;
  try {
    const campaign::CampaignSpec c = campaign::load_campaign(o.file);
    const campaign::Plan plan = campaign::make_plan(c);
    const fs::path workdir = fs::absolute(o.workdir.empty() ? default_workdir(c.name) : o.workdir);
    fs::create_directories(workdir);
    if (rank == 0) {
      store::Store db = store::Store::open(o.db.empty() ? default_db(workdir.string()) : o.db);
      register_jobs(db, c, plan);
      logger()->info("campaign {}: {} jobs, work directory {}, {} rank(s)", c.name, plan.jobs.size(), workdir.string(), size);
      rc = size > 1 ? run_scheduler(plan, db, size) : run_serial(c, plan, db, workdir);
      // this campaign's jobs only: the database may hold other campaigns' too
      std::set<std::string> mine;
      for (const campaign::PlannedJob& j : plan.jobs) mine.insert(j.id);
      std::size_t done = 0;
      for (const store::JobInfo& j : db.all_jobs()) done += j.status == JobStatus::done && mine.count(j.row.id);
      logger()->info("campaign {}: {} of {} jobs done{}", c.name, done, plan.jobs.size(),
                     rc == exit_interrupted ? " (interrupted: run again to continue)" : "");
    } else {
      run_worker(c, plan, workdir, rank);
    }
  } catch (const campaign::CampaignError& e) {
    if (rank == 0)
      for (const campaign::SpecError& s : e.errors) std::fprintf(stderr, "%s\n", s.str().c_str());
    rc = 2;
    if (mpi) MPI_Abort(MPI_COMM_WORLD, rc);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "grainpress run: %s\n", e.what());
    rc = 2;
    if (mpi) MPI_Abort(MPI_COMM_WORLD, rc);
  }
  if (mpi) {
    MPI_Bcast(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD);  // every rank exits with rank 0's status
    MPI_Finalize();
  }
  return rc;
}

}  // namespace gp::run
