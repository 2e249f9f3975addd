// grainpress run FILE [--db results.sqlite] [--workdir DIR] [--threads T]
//                     [--replace-plan] [--recompute-lost] [--ranks-per-job K]
// Runs every pending job of the campaign and resumes every interrupted one
// (campaign/run/runner.hpp has the decisions: defaults, order, exit status
// 0 done / 1 a job failed / 2 bad input / 75 interrupted, MPI).
#include "campaign/cli/run.hpp"

#include "campaign/cli/options.hpp"

#include <memory>
#include <string>

#include "campaign/run/runner.hpp"

namespace gp::cli {

void setup_run(CLI::App& app) {
  auto o = std::make_shared<run::RunOptions>();
  CLI::App* sub = app.add_subcommand("run", "Run (or resume) every pending job of a campaign; works under mpirun");
  sub->add_option("file", o->file, "campaign YAML file")->required();
  sub->add_option("--db", o->db, "results database (default: <workdir>/results.sqlite)");
  sub->add_option("--workdir", o->workdir,
                  "work directory for scenes and checkpoints (default: ./grainpress-work/<name>)");
  sub->add_option("--threads", o->threads, "OpenMP threads per rank (default: all cores; 1 under mpirun)")
      ->check(count(0, max_threads));
  sub->add_flag("--replace-plan", o->replace_plan,
                "the campaign file was edited on purpose: retire the jobs the database holds for it that it no longer "
                "plans (they leave the views and `status`), instead of refusing");
  sub->add_flag("--recompute-lost", o->recompute_lost,
                "compute again from step 0 the compactions whose checkpoints outlived their rows in the database "
                "(database lost or replaced), instead of refusing");
  sub->add_option("--ranks-per-job", o->ranks_per_job,
                  "under mpirun -np N: run each compaction on a group of K ranks, decomposed (N a multiple of K; "
                  "default 1, a job per rank)")
      ->check(count(1, max_ranks_per_job));
  sub->callback([o]() {
    const int rc = run::run_campaign(*o);
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace gp::cli
