// grainpress export --job ID [--target PHI] --out FILE.dump [--db DB] [--workdir DIR]
// Writes a LAMMPS dump (OVITO opens it) of a compaction's state: at a target
// phi (the file the compaction wrote when it passed the target), or without
// --target from its newest checkpoint that reads back. ID may also be a
// measurement job (its input state). The work directory defaults to the
// database's directory (where `grainpress run` puts it). --target must be a
// finite phi in (0, 1] (options.hpp); the dump is written beside --out and
// renamed (core/io/lammps_dump.hpp), so --out is never left partial.
#include "campaign/cli/export.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "campaign/checkpoint/checkpoint_set.hpp"
#include "campaign/cli/db_option.hpp"
#include "campaign/cli/options.hpp"
#include "campaign/run/jobs.hpp"
#include "campaign/store/store.hpp"
#include "core/io/lammps_dump.hpp"

namespace gp::cli {

namespace {
struct ExportOptions {
  std::string job, db, workdir, out, file;
  double target = NAN;
};

void run_export(const ExportOptions& o) {
  namespace fs = std::filesystem;
  const std::string dbp = resolve_db(o.db, o.file);
  store::Store db = store::Store::open(dbp, store::OpenMode::read_only);
  const auto info = db.job(o.job);
  if (!info) throw std::runtime_error("no job " + o.job + " in " + dbp);
  const fs::path workdir = o.workdir.empty() ? fs::absolute(dbp).parent_path() : fs::path(o.workdir);
  fs::path from;
  if (info->row.kind == store::JobKind::measure) {
    const auto c = db.checkpoints(o.job);
    if (c.empty()) throw std::runtime_error("measurement " + o.job + " has not run yet");
    from = c.front().path;
  } else if (std::isfinite(o.target)) {
    from = run::target_path(workdir, o.job, o.target);
    if (!fs::exists(from)) throw std::runtime_error("no state of " + o.job + " at phi " + std::to_string(o.target) + " (" + from.string() + ")");
  } else {
    const checkpoint::CheckpointSet set(run::checkpoint_dir(workdir), o.job);
    const auto latest = set.latest_good();
    if (!latest.found()) throw std::runtime_error("no readable checkpoint of " + o.job + " in " + set.dir().string());
    from = latest.path;
  }
  const checkpoint::Checkpoint c = checkpoint::read_checkpoint(from);
  write_lammps_dump(c.system, o.out);
  std::printf("wrote %s (step %lld, %zu particles) from %s\n", o.out.c_str(), static_cast<long long>(c.system.step),
              c.system.size(), from.string().c_str());
}
}  // namespace

void setup_export(CLI::App& app) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand("export", "Write a job's state as a LAMMPS dump (for OVITO)");
  sub->add_option("--job", o->job, "job id (compaction or measurement)")->required();
  sub->add_option("--target", o->target, "target phi of the campaign (default: the newest checkpoint)")
      ->check(finite_range(0.0, 1.0, true));
  sub->add_option("--out", o->out, "dump file to write")->required();
  sub->add_option("--db", o->db, "results database");
  sub->add_option("--campaign", o->file, "campaign YAML file (finds its default database)");
  sub->add_option("--workdir", o->workdir, "work directory (default: the database's directory)");
  sub->callback([o]() {
    try {
      run_export(*o);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "grainpress export: %s\n", e.what());
      throw CLI::RuntimeError(2);
    }
  });
}

}  // namespace gp::cli
