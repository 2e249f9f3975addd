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
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include "campaign/checkpoint/checkpoint_set.hpp"
#include "campaign/plan/plan.hpp"
#include "campaign/run/jobs.hpp"
#include "campaign/run/log.hpp"
#include "campaign/run/mpi_link.hpp"
#include "campaign/run/progress.hpp"
#include "campaign/run/rank_group.hpp"
#include "campaign/run/signals.hpp"
#include "campaign/spec/load_campaign.hpp"
#include "campaign/store/run_lock.hpp"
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

// A run that must not start (another run holds the lock, the plan changed,
// rows are lost): the message says what and what to do; exit status 2.
struct Refusal : std::runtime_error {
  using std::runtime_error::runtime_error;
};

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
  CampaignEta eta{plan, 1};  // remaining time, logged at every start and finish (progress.hpp)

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
    log_remaining();
  }
  void log_remaining() {
    std::map<std::string, JobStatus> st;
    for (const store::JobInfo& j : db.all_jobs()) st[j.row.id] = j.status;
    std::string line = eta.remaining(st, attempted);
    if (line != eta_said) logger()->info("{}", line);  // a start right after a finish changes nothing
    eta_said = std::move(line);
  }
  std::string eta_said = {};  // the last remaining-time line logged
  void finished(const std::string& id, JobStatus s, double wall, std::int64_t ps, const std::string& error) {
    db.finish_job(id, s, wall, ps, error);
    assigned.erase(id);
    if (s == JobStatus::failed) {
      any_failed = true;
      db.log_event(store::Level::error, error, std::string_view(id));
      logger()->error("job {} failed: {}", id, error);
    }
    if (s == JobStatus::interrupted) interrupted = true;
    eta.finished(s == JobStatus::done, wall, ps);
    log_remaining();
  }
  int exit_code() const { return interrupted ? exit_interrupted : any_failed ? 1 : 0; }
};

void register_jobs(store::Store& db, const campaign::CampaignSpec& c, const campaign::Plan& plan) {
  const std::int64_t cid = db.upsert_campaign({c.name, c.file, read_text(c.file)});
  for (const PlannedJob& j : plan.jobs) db.insert_job_if_absent(campaign::job_row(j, cid));
}

// ---------------------------------------------------------------- the plan
// The fields of a canonical string ("tag{a=1;b=2}", a measurement's
// "<compaction id>|tag{...}"), to name what an edit changed.
std::vector<std::string> fields_of(const std::string& canonical) {
  std::vector<std::string> out;
  std::string cur;
  const std::size_t bar = canonical.find('|');
  if (bar != std::string::npos) out.push_back("compaction " + canonical.substr(0, bar));
  for (char ch : canonical.substr(bar == std::string::npos ? 0 : bar + 1)) {
    if (ch == ';' || ch == '{' || ch == '}' || ch == '|') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

// "field was X, now Y" against the planned job of the same kind that shares
// the most fields with the stored one.
std::string what_differs(const std::string& old_canonical, store::JobKind kind, const campaign::Plan& plan) {
  const std::vector<std::string> old_f = fields_of(old_canonical);
  const std::set<std::string> old_set(old_f.begin(), old_f.end());
  const PlannedJob* best = nullptr;
  std::size_t best_common = 0;
  for (const PlannedJob& j : plan.jobs) {
    if (j.kind != kind) continue;
    std::size_t common = 0;
    for (const std::string& f : fields_of(j.canonical)) common += old_set.count(f);
    if (!best || common > best_common) best = &j, best_common = common;
  }
  if (!best) return "no job of its kind is planned now";
  const std::vector<std::string> new_f = fields_of(best->canonical);
  const std::set<std::string> new_set(new_f.begin(), new_f.end());
  std::string was, now;
  for (const std::string& f : old_f)
    if (!new_set.count(f)) was += (was.empty() ? "" : ", ") + f;
  for (const std::string& f : new_f)
    if (!old_set.count(f)) now += (now.empty() ? "" : ", ") + f;
  return "was " + (was.empty() ? std::string("-") : was) + "; the nearest planned job " + best->id + " has " +
         (now.empty() ? std::string("-") : now);
}

// The jobs the database holds in this campaign's plan that the file no
// longer plans (only jobs that disappear: added ones are no conflict).
std::vector<store::JobInfo> orphaned_jobs(store::Store& db, const campaign::CampaignSpec& c,
                                          const campaign::Plan& plan) {
  std::vector<store::JobInfo> out;
  const std::optional<std::int64_t> cid = db.campaign_id(c.name);
  if (!cid) return out;
  for (store::JobInfo& j : db.campaign_jobs(*cid))
    if (!plan.find(j.row.id)) out.push_back(std::move(j));
  return out;
}

std::string describe_orphans(store::Store& db, const std::string& db_path, const campaign::CampaignSpec& c,
                             const campaign::Plan& plan, const std::vector<store::JobInfo>& orphans) {
  std::ostringstream m;
  m << "campaign '" << c.name << "' in the results database " << db_path
    << " was planned differently: " << orphans.size() << " of its jobs are not in " << c.file
    << " any more (the campaign is the plan: its old jobs would stay beside the new ones in the views):";
  constexpr std::size_t shown = 12;
  for (std::size_t k = 0; k < orphans.size() && k < shown; ++k) {
    const store::JobInfo& j = orphans[k];
    m << "\n  " << store::to_string(j.row.kind) << " " << j.row.id << " (" << store::to_string(j.status);
    if (j.row.eps_p) m << ", eps_p " << *j.row.eps_p;
    m << "): " << what_differs(db.job_canonical(j.row.id), j.row.kind, plan);
  }
  if (orphans.size() > shown) m << "\n  ... and " << orphans.size() - shown << " more";
  m << "\nRun again with --replace-plan to retire them (their rows stay in the tables, but no view and no "
       "`grainpress status` shows them and they never run), or restore the campaign file, or use another --db.";
  return m.str();
}

// ---------------------------------------------------------------- lost rows
// A compaction whose checkpoints are in the work directory but whose rows up
// to the newest one's step are not all in the database: the database was
// lost or replaced since (a resume would leave a gap before that step).
struct LostJob {
  const PlannedJob* job = nullptr;
  std::int64_t step = 0;                // newest checkpoint on disk
  std::int64_t rows = 0, expected = 0;  // rows on the grid up to it: stored, and taken
};

std::vector<LostJob> lost_jobs(store::Store& db, const campaign::CampaignSpec& c, const campaign::Plan& plan,
                               const fs::path& workdir) {
  std::vector<LostJob> out;
  if (!fs::is_directory(checkpoint_dir(workdir))) return out;
  for (const PlannedJob& j : plan.jobs) {
    if (j.kind != store::JobKind::compact) continue;
    // By name: the newest file's step. Its rows were committed before it was
    // written (store.hpp), so with the database intact they are all there,
    // whichever file a resume ends up reading.
    const std::vector<checkpoint::CheckpointSet::Entry> files =
        checkpoint::CheckpointSet(checkpoint_dir(workdir), j.id).list();
    if (files.empty()) continue;
    const std::int64_t every = std::max<std::int64_t>(1, c.variants.at(j.variant).protocol.thermo_every);
    LostJob l{&j, files.front().step, 0, files.front().step / every + 1};
    l.rows = db.rows_on_grid(j.id, l.step, every);
    if (l.rows < l.expected) out.push_back(l);
  }
  return out;
}

std::string describe_lost(const std::string& db_path, const fs::path& workdir, const std::vector<LostJob>& lost) {
  std::ostringstream m;
  m << "the results database " << db_path << " lacks the time series that the checkpoints in "
    << checkpoint_dir(workdir).string() << " continue (the database was lost, emptied or replaced since they were "
    << "written): resuming would leave a gap. " << lost.size() << " compaction(s):";
  constexpr std::size_t shown = 20;
  for (std::size_t k = 0; k < lost.size() && k < shown; ++k) {
    const LostJob& l = lost[k];
    m << "\n  " << l.job->id << " (eps_p " << l.job->eps_p << ", seed " << l.job->seed << "): checkpoint at step "
      << l.step << ", " << l.rows << " of its " << l.expected << " rows from step 0 to " << l.step << " stored";
  }
  if (lost.size() > shown) m << "\n  ... and " << lost.size() - shown << " more";
  m << "\nRestore the database (the .sqlite file together with its -wal file, if any), or run again with "
       "--recompute-lost to compute these jobs again from step 0 (their checkpoints, target and branch files are "
       "deleted first).";
  return m.str();
}

void remove_prefixed(const fs::path& dir, const std::string& prefix) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  std::vector<fs::path> doomed;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename().string().rfind(prefix, 0) == 0) doomed.push_back(e.path());
  for (const fs::path& p : doomed) fs::remove(p);
}

// --recompute-lost: the jobs start again from step 0, and what they left in
// the work directory goes, so nothing of the old trajectory is resumed or
// shared before the new rows exist (a trunk's branch files would release
// its branches at once, and they would copy rows not yet computed).
void recompute_lost(store::Store& db, const campaign::Plan& plan, const fs::path& workdir,
                    const std::vector<LostJob>& lost) {
  for (const LostJob& l : lost) {
    const PlannedJob& j = *l.job;
    remove_prefixed(checkpoint_dir(workdir), j.id + ".");
    remove_prefixed(workdir / "targets", j.id + ".");
    remove_prefixed(workdir / "branches", j.id + ".");  // its own branch file and its ladder states
    db.forget_progress(j.id, j.trunk.empty() ? JobStatus::pending : JobStatus::waiting);
    for (const std::string& b : j.branches) {
      const PlannedJob* bj = plan.find(b);
      if (!bj || !checkpoint::CheckpointSet(checkpoint_dir(workdir), b).list().empty()) continue;  // has its own state
      fs::remove(branch_path(workdir, b));
      db.forget_progress(b, JobStatus::waiting);
    }
    db.log_event(store::Level::warn,
                 "--recompute-lost: rows up to the checkpoint at step " + std::to_string(l.step) +
                     " were missing from the database; computing again from step 0",
                 std::string_view(j.id));
    logger()->warn("job {}: rows missing from the database; computing again from step 0", j.id);
  }
}

JobOutcome timed_run(const JobContext& ctx, const PlannedJob& j, double* wall) {
  const auto t0 = std::chrono::steady_clock::now();
  logger()->info("[{} r{}] {} job started", j.id, ctx.rank, store::to_string(j.kind));
  JobOutcome o = run_job(ctx, j);
  *wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  logger()->info("[{} r{}] {} in {:.1f} s", j.id, ctx.rank, store::to_string(o.status), *wall);
  return o;
}

// A group's leader runs a compaction with its group (the others wait in
// RankGroup::next_job for it), any other job alone.
JobOutcome group_run(const JobContext& ctx, const RankGroup* group, const PlannedJob& j, double* wall) {
  if (!group || j.kind != store::JobKind::compact) return timed_run(ctx, j, wall);
  group->announce(j.id);
  JobContext with = ctx;
  with.group = group;
  return timed_run(with, j, wall);
}

// One process (or a one-rank MPI run): rank 0 runs every job itself; with
// one group of ranks (--ranks-per-job = the world's size), its leader
// runs them on the group.
int run_serial(const campaign::CampaignSpec& c, const campaign::Plan& plan, store::Store& db, const fs::path& workdir,
               const RankGroup* group = nullptr) {
  Scheduler sch{plan, db, {}, {}};
  LocalSink sink(db);
  JobContext ctx{&c, &plan, workdir, &sink, stop_flag(), 0};
  while (*stop_flag() == 0) {
    const PlannedJob* j = sch.next();
    if (!j) break;
    sch.started(*j, 0);
    double wall = 0;
    const JobOutcome o = group_run(ctx, group, *j, &wall);
    sch.finished(j->id, o.status, wall, o.particle_steps, o.error);
  }
  if (group) group->announce(std::string());  // the group's other ranks leave
  if (*stop_flag() != 0) sch.interrupted = true;
  return sch.exit_code();
}

// Rank 0 of an N > 1 run: hands out jobs to `workers` ranks (each alone, or
// each a group's leader), commits what they send.
int run_scheduler(const campaign::Plan& plan, store::Store& db, int workers) {
  Scheduler sch{plan, db, {}, {}};
  sch.eta = CampaignEta(plan, workers);  // jobs run on the workers at once
  LocalSink sink(db);
  std::deque<int> idle;
  int active = workers;  // workers not yet told to stop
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
      } catch (const store::DatabaseLost&) {
        throw;  // the whole run stops (MPI_Abort below), not just the job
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

// Ranks 1..N-1, or the leaders of groups 1.. (--ranks-per-job).
void run_worker(const campaign::CampaignSpec& c, const campaign::Plan& plan, const fs::path& workdir, int rank,
                const RankGroup* group = nullptr) {
  MpiSink sink;
  JobContext ctx{&c, &plan, workdir, &sink, stop_flag(), rank};
  mpi_send(0, tag_ready, std::string());
  for (;;) {
    int tag = 0;
    const std::vector<char> msg = mpi_recv(0, -1, nullptr, &tag);
    if (tag == tag_stop) {
      if (group) group->announce(std::string());  // the group's other ranks leave
      return;
    }
    if (tag != tag_job) continue;
    const std::string id(msg.begin(), msg.end());
    const PlannedJob* j = plan.find(id);
    DoneMsg d;
    d.id = id;
    if (!j) {
      d.status = "failed";
      d.error = "rank " + std::to_string(rank) + " does not know job " + id + " (different campaign file?)";
    } else {
      const JobOutcome o = group_run(ctx, group, *j, &d.wall_seconds);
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
  int threading = 0;
  if (mpi && o.ranks_per_job > 1) {
    // rank 0 may schedule on a thread beside its group's work (below)
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_MULTIPLE, &threading);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
  } else if (mpi) {
    MPI_Init(nullptr, nullptr);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    MPI_Comm_size(MPI_COMM_WORLD, &size);
  }
  if (o.threads > 0) omp_set_num_threads(o.threads);
  else if (mpi) omp_set_num_threads(1);
  // Groups of ranks (runner.hpp, MPI): refused before anything is read,
  // alike on every rank (no message between them needed).
  const int k = o.ranks_per_job;
  if (k != 1) {
    const std::string kk = std::to_string(k);
    std::string why;
    if (k < 1) why = "--ranks-per-job " + kk + ": at least 1";
    else if (!mpi) why = "--ranks-per-job " + kk + " needs MPI: run under mpirun -np N with N a multiple of " + kk;
    else if (k > size)
      why = "--ranks-per-job " + kk + " is more than the " + std::to_string(size) + " ranks of the run";
    else if (size % k != 0)
      why = "--ranks-per-job " + kk + " does not divide the " + std::to_string(size) +
            " ranks of the run into groups of " + kk + " (mpirun -np N with N a multiple of " + kk + ")";
    if (!why.empty()) {
      if (rank == 0) std::fprintf(stderr, "grainpress run: %s\n", why.c_str());
      if (mpi) MPI_Finalize();
      return 2;
    }
  }
  std::unique_ptr<RankGroup> group;
  if (k > 1) group = std::make_unique<RankGroup>(k);
  const int groups = size / k;
  // Several groups: rank 0 schedules on a second thread and leads group 0
  // on its first, so every group runs jobs; two duplicates of the world
  // keep the scheduler's messages apart from its own worker's (set_link).
  // Without MPI_THREAD_MULTIPLE group 0 only schedules.
  const bool zero_runs_jobs = k > 1 && groups > 1 && threading >= MPI_THREAD_MULTIPLE;
  MPI_Comm to_zero = MPI_COMM_NULL, from_zero = MPI_COMM_NULL;
  if (zero_runs_jobs) {
    MPI_Comm_dup(MPI_COMM_WORLD, &to_zero);
    MPI_Comm_dup(MPI_COMM_WORLD, &from_zero);
    set_link(to_zero, from_zero);
  }
  install_signal_handlers();
  int rc = 0;
  try {
    const campaign::CampaignSpec c = campaign::load_campaign(o.file);
    const campaign::Plan plan = campaign::make_plan(c);
    const fs::path workdir = fs::absolute(o.workdir.empty() ? default_workdir(c.name) : o.workdir);
    fs::create_directories(workdir);
    if (rank == 0) {
      const std::string db_path = o.db.empty() ? default_db(workdir.string()) : o.db;
      // One run per work directory and per database (store/run_lock.hpp),
      // taken before anything is read or written.
      const store::RunLock work_lock((workdir / "run.lock").string(), "the work directory " + workdir.string());
      // beside the file itself: a database reached through a symbolic link is locked once
      const store::RunLock db_lock(fs::weakly_canonical(fs::absolute(db_path)).string() + ".lock",
                                   "the results database " + db_path);
      store::Store db = store::Store::open(db_path);
      // Before anything changes: the plan the database holds, and the rows
      // the checkpoints continue.
      const std::vector<store::JobInfo> orphans = orphaned_jobs(db, c, plan);
      if (!orphans.empty() && !o.replace_plan) throw Refusal(describe_orphans(db, db_path, c, plan, orphans));
      const std::vector<LostJob> lost = lost_jobs(db, c, plan, workdir);
      if (!lost.empty() && !o.recompute_lost) throw Refusal(describe_lost(db_path, workdir, lost));
      register_jobs(db, c, plan);
      if (!orphans.empty()) {
        std::vector<std::string> ids;
        for (const store::JobInfo& j : orphans) ids.push_back(j.row.id);
        const std::int64_t n = db.retire_jobs(*db.campaign_id(c.name), ids);
        logger()->info("campaign {}: {} job(s) no longer in the plan taken out of it ({} retired)", c.name, ids.size(),
                       n);
      }
      if (!lost.empty()) recompute_lost(db, plan, workdir, lost);
      db.database().checkpoint_wal();
      if (k > 1)
        logger()->info("campaign {}: {} jobs, work directory {}, {} ranks in {} group(s) of {}{}", c.name,
                       plan.jobs.size(), workdir.string(), size, groups, k,
                       groups == 1 || zero_runs_jobs ? "" : " (the first only schedules: no MPI_THREAD_MULTIPLE)");
      else
        logger()->info("campaign {}: {} jobs, work directory {}, {} rank(s)", c.name, plan.jobs.size(),
                       workdir.string(), size);
      if (k == 1) rc = size > 1 ? run_scheduler(plan, db, size - 1) : run_serial(c, plan, db, workdir);
      else if (groups == 1) rc = run_serial(c, plan, db, workdir, group.get());
      else if (!zero_runs_jobs) rc = run_scheduler(plan, db, groups - 1);
      else {
        std::thread scheduler([&] {
          try {
            rc = run_scheduler(plan, db, groups);
          } catch (const std::exception& e) {
            std::fprintf(stderr, "grainpress run: %s\n", e.what());
            std::fflush(stderr);
            MPI_Abort(MPI_COMM_WORLD, 2);
          }
        });
        run_worker(c, plan, workdir, 0, group.get());
        scheduler.join();
      }
      // this campaign's jobs only: the database may hold other campaigns' too
      std::set<std::string> mine;
      for (const campaign::PlannedJob& j : plan.jobs) mine.insert(j.id);
      std::size_t done = 0;
      for (const store::JobInfo& j : db.all_jobs()) done += j.status == JobStatus::done && mine.count(j.row.id);
      logger()->info("campaign {}: {} of {} jobs done{}", c.name, done, plan.jobs.size(),
                     rc == exit_interrupted ? " (interrupted: run again to continue)" : "");
      db.database().checkpoint_wal();
    } else if (k == 1) {
      run_worker(c, plan, workdir, rank);
    } else if (group->index() > 0 && group->leader()) {
      run_worker(c, plan, workdir, rank, group.get());
    } else if (group->index() > 0 || groups == 1 || zero_runs_jobs) {
      run_group_member(c, plan, workdir, *group, rank);
    }  // else the coordinator's group, with others to run the jobs: waits below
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
    // every rank exits with rank 0's status (with groups: waiting without spinning a core)
    if (group) rc = agree_exit_status(rc);
    else MPI_Bcast(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD);
    group.reset();
    if (zero_runs_jobs) {
      set_link(MPI_COMM_WORLD, MPI_COMM_WORLD);
      MPI_Comm_free(&to_zero);
      MPI_Comm_free(&from_zero);
    }
    MPI_Finalize();
  }
  return rc;
}

}  // namespace gp::run
