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
//    One `run` at a time per database: two concurrent runs would both take
//    the "running" jobs. A branch of a shared trajectory (plan.hpp) is
//    'waiting' until its trunk releases it (a sink call, so under MPI rank 0
//    learns of it while the trunk runs); it runs from step 0 instead if its
//    trunk is done or failed without releasing it.
//  - Each state change is one transaction (store.hpp): start_job (running,
//    attempts + 1, host, rank), finish_job (done / interrupted / failed, wall
//    seconds, particle-steps, error).
//  - Exit status: 0 all done; 1 some job failed (others ran); 2 bad campaign
//    or unusable database; 75 (EX_TEMPFAIL) interrupted by SIGINT/SIGTERM,
//    with checkpoints written: run again to continue.
//  - MPI: initialised only when launched by mpirun/srun (OMPI_COMM_WORLD_SIZE,
//    PMI_SIZE or PMIX_RANK set), so the plain binary needs no MPI runtime.
//    With one rank that rank runs the jobs. With N > 1 ranks rank 0 only
//    schedules and owns the database; ranks 1..N-1 each run one job at a
//    time and send their rows (mpi_link.hpp). One OpenMP thread per rank
//    under mpirun unless --threads says otherwise.
#include <string>

namespace gp::run {

struct RunOptions {
  std::string file;
  std::string db;       // empty: <workdir>/results.sqlite
  std::string workdir;  // empty: ./grainpress-work/<name>
  int threads = 0;      // 0: OMP default (1 under mpirun)
  bool quiet = false;
};

inline constexpr int exit_interrupted = 75;

int run_campaign(const RunOptions& o);

// The defaults above, for status/query/export.
std::string default_workdir(const std::string& campaign_name);
std::string default_db(const std::string& workdir);

}  // namespace gp::run
