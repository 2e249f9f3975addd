#pragma once
// The runner: `grainpress run FILE` (and under mpirun).
//
// Decisions (issue 4):
//  - Work directory: --workdir, default ./grainpress-work/<campaign name>/
//    (in the current directory, never beside the campaign file, so a campaign
//    in a read-only or source tree runs). Database: --db, default
//    <workdir>/results.sqlite. Inside: scenes/, checkpoints/, targets/,
//    snapshots/.
//  - Every run re-plans the file, records the campaign and inserts the
//    jobs it lacks (existing ids keep their status), then runs, in plan
//    order (builds, then each compaction and its measurements) and only once the parent is
//    done, every job that is pending, interrupted, running (left so by a
//    kill: it resumes from its checkpoints) or failed (retried once per run).
//    A branch of a shared trajectory (plan.hpp) is 'waiting' until its trunk
//    releases it (a sink call, so under MPI rank 0 learns of it while the
//    trunk runs); it runs from step 0 instead if its trunk is done or failed
//    without releasing it.
//  - Issue 25, before any job runs (rank 0):
//    * One run per database and per work directory: flock(2) on
//      "<db>.lock" (beside the file a symbolic link leads to) and
//      "<workdir>/run.lock" (store/run_lock.hpp); a second
//      run refuses at once (exit 2) naming the holder's pid, host and start.
//      status, query and export take no lock.
//    * The campaign is the plan: the jobs the database holds in this
//      campaign's plan (campaign_jobs) that the file no longer plans (an edit
//      changed their parameters, or removed an eps_p or a target) refuse the
//      run (exit 2), naming each job and what differs from the nearest
//      planned job's canonical string. --replace-plan retires them instead
//      (store.hpp): their rows stay, the views and `grainpress status` leave
//      them out, and none of them runs or stays running. Jobs the file adds
//      are no conflict.
//    * Lost rows: a compaction with checkpoints in <workdir>/checkpoints
//      whose rows (step 0 and every thermo_every steps) up to the newest
//      checkpoint's step are not all in the database means the database was
//      lost, emptied or replaced: resuming would leave a gap. The run refuses
//      (exit 2) naming the database, the jobs and the rows missing;
//      --recompute-lost deletes those jobs' checkpoints, target files and
//      branch files (and the branch files of their branches without state
//      of their own) and runs them from step 0.
//    * A database deleted or replaced during the run: every transaction
//      checks that the path still names the file opened (Database::check_file);
//      the run stops with that error (exit 2), checkpoints intact.
//    * WAL: the database is the .sqlite file plus its -wal while a run has
//      it open; the WAL is folded into the .sqlite file at each job's end
//      and at the run's end (database.hpp).
//  - Each state change is one transaction (store.hpp): start_job (running,
//    attempts + 1, host, rank), finish_job (done / interrupted / failed, wall
//    seconds, particle-steps, error).
//  - Exit status: 0 all done; 1 some job failed (others ran); 2 bad campaign,
//    unusable database or a refusal above; 75 (EX_TEMPFAIL) interrupted by SIGINT/SIGTERM,
//    with checkpoints written: run again to continue.
//  - MPI: initialised only when launched by mpirun/srun (OMPI_COMM_WORLD_SIZE,
//    PMI_SIZE or PMIX_RANK set), so the plain binary needs no MPI runtime.
//    With one rank that rank runs the jobs. With N > 1 ranks rank 0 only
//    schedules and owns the database; ranks 1..N-1 each run one job at a
//    time and send their rows (mpi_link.hpp). One OpenMP thread per rank
//    under mpirun unless --threads says otherwise.
//  - --ranks-per-job K > 1 (rank_group.hpp): the world in N/K groups of K
//    consecutive ranks; a compaction runs on a group, all its ranks in
//    step through the group's DomainBackend, its leader (lowest rank)
//    alone writing files and sending rows (jobs.hpp, JobGroup); build and
//    measurement jobs on the leader alone. One group: its leader is rank 0,
//    owns the database and runs the jobs as one rank does. Several: rank 0
//    schedules on a second thread (MPI_THREAD_MULTIPLE; the messages to
//    and from rank 0 on two duplicates of the world, mpi_link.hpp
//    set_link) and leads group 0 on its first, so every group's leader is
//    a worker; without MPI_THREAD_MULTIPLE group 0 only schedules (its
//    other ranks idle). The ranks waiting for a job or for the run's end
//    sleep between tests of their request, never polling a core.
//    Refused before anything is read (exit 2): K < 1, K > N, N not a
//    multiple of K, K > 1 without MPI.
#include <string>

namespace gp::run {

struct RunOptions {
  std::string file;
  std::string db;       // empty: <workdir>/results.sqlite
  std::string workdir;  // empty: ./grainpress-work/<name>
  int threads = 0;      // 0: OMP default (1 under mpirun)
  bool quiet = false;
  bool replace_plan = false;    // retire the jobs of an edited campaign that it no longer plans
  bool recompute_lost = false;  // compute again from step 0 the compactions whose rows the database lost
  int ranks_per_job = 1;        // K: each job on a group of K ranks (MPI; top of this file)
};

inline constexpr int exit_interrupted = 75;

int run_campaign(const RunOptions& o);

// The defaults above, for status/query/export.
std::string default_workdir(const std::string& campaign_name);
std::string default_db(const std::string& workdir);

}  // namespace gp::run
