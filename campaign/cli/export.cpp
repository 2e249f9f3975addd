// grainpress export (--job ID [--target PHI] [--db DB] [--workdir DIR] | --checkpoint FILE.h5)
//                   --out FILE [--format dump|data]
// Writes a saved state as a LAMMPS dump (OVITO, MDAnalysis) or as a LAMMPS
// data file (`grainpress md --data`, LAMMPS's read_data, MDAnalysis, ASE).
// The state: a compaction's at a target phi (the file the compaction wrote
// when it passed the target), or without --target its newest checkpoint
// that reads back; ID may also be a measurement job (its input state). Or
// any checkpoint or target-state file named by --checkpoint (no database).
// The files are looked up in the database's artifacts table (what the run
// recorded it wrote, paths relative to the database's directory resolved
// against it: store.hpp), so they are found wherever the database is; a
// database without them (older than schema 3) or --workdir DIR falls back to
// the work directory's layout (campaign/run/jobs.hpp), DIR defaulting to the
// database's directory (where `grainpress run` puts it when --db is not
// given). --target must be a finite phi in (0, 1] (options.hpp).
//
// --format defaults to `data` when --out ends in ".data" and to `dump`
// otherwise. The dump: core/io/lammps_dump.hpp (columns id type mol x y z ix
// iy iz vx vy vz fx fy fz excess, rows by id). The data file:
// core/io/lammps_data.hpp's write_lammps_data (atom_style bond: id mol type
// x y z ix iy iz, the project's reader's and LAMMPS's column order; Masses,
// Velocities, Bonds; %.17g, so positions, velocities, image flags, ids,
// types, grains and the bond list read back exactly). Each bond's r0, e_p
// and activation flag are its line's comment and each edge its axis line's
// (lammps_data.hpp), so `grainpress md --data` continues a stretched or
// yielded state with its own forces, bit for bit; readers that skip
// comments (LAMMPS, MDAnalysis, ASE) see a plain atom_style bond file.
// Both files are written beside --out and renamed, so --out is never left
// partial.
#include "campaign/cli/export.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "campaign/checkpoint/checkpoint_set.hpp"
#include "campaign/cli/db_option.hpp"
#include "campaign/cli/options.hpp"
#include "campaign/plan/plan.hpp"
#include "campaign/run/jobs.hpp"
#include "campaign/store/store.hpp"
#include "core/io/lammps_data.hpp"
#include "core/io/lammps_dump.hpp"

namespace gp::cli {

namespace {
struct ExportOptions {
  std::string job, db, workdir, out, file, checkpoint, format;
  double target = NAN;
};

namespace fs = std::filesystem;

// The checkpoint file the options name.
fs::path state_file(const ExportOptions& o) {
  if (!o.checkpoint.empty()) return o.checkpoint;
  const std::string dbp = resolve_db(o.db, o.file);
  store::Store db = store::Store::open(dbp, store::OpenMode::read_only);
  const auto info = db.job(o.job);
  if (!info) throw std::runtime_error("no job " + o.job + " in " + dbp);
  const fs::path workdir = o.workdir.empty() ? fs::absolute(dbp).parent_path() : fs::path(o.workdir);
  if (info->row.kind == store::JobKind::measure) {
    const auto c = db.checkpoints(o.job);
    if (c.empty()) throw std::runtime_error("measurement " + o.job + " has not run yet");
    return c.front().path;
  }
  // The artifacts the run recorded (none with --workdir: the layout there is asked for).
  const std::vector<store::ArtifactRow> recorded =
      o.workdir.empty()
          ? db.artifacts(o.job, std::isfinite(o.target) ? store::ArtifactKind::target : store::ArtifactKind::checkpoint)
          : std::vector<store::ArtifactRow>{};
  if (std::isfinite(o.target)) {
    // the target as the file names it (campaign/plan/plan.hpp), as the layout below does
    for (const store::ArtifactRow& a : recorded)
      if (campaign::target_file_name(o.job, a.target_phi) == campaign::target_file_name(o.job, o.target)) {
        const fs::path p = db.resolve_artifact(a.path);
        if (!fs::exists(p))
          throw std::runtime_error("the state of " + o.job + " at phi " + std::to_string(o.target) +
                                   " is recorded in " + dbp + " as " + p.string() + ", which does not exist");
        return p;
      }
  } else if (!recorded.empty()) {
    // newest first; a damaged file falls back to an older one, as CheckpointSet::latest_good does
    std::string rejected;
    for (auto a = recorded.rbegin(); a != recorded.rend(); ++a) {
      const fs::path p = db.resolve_artifact(a->path);
      try {
        (void)checkpoint::read_checkpoint(p);
        if (!rejected.empty()) std::fprintf(stderr, "grainpress export: skipped %s\n", rejected.c_str());
        return p;
      } catch (const checkpoint::CheckpointError& e) {
        rejected += (rejected.empty() ? "" : "; ") + p.string() + " (" + e.what() + ")";
      }
    }
    throw std::runtime_error("no readable checkpoint of " + o.job + " among those " + dbp + " records: " + rejected);
  }
  if (std::isfinite(o.target)) {
    const fs::path from = run::target_path(workdir, o.job, o.target);
    if (!fs::exists(from))
      throw std::runtime_error("no state of " + o.job + " at phi " + std::to_string(o.target) + " (" + from.string() +
                               ")");
    return from;
  }
  const checkpoint::CheckpointSet set(run::checkpoint_dir(workdir), o.job);
  const auto latest = set.latest_good();
  if (!latest.found()) throw std::runtime_error("no readable checkpoint of " + o.job + " in " + set.dir().string());
  return latest.path;
}

// write_lammps_data writes in place: here it writes a temporary beside
// `out`, renamed over it once complete.
void write_data_file(const System& s, const std::string& out) {
  const std::string tmp = out + ".tmp." + std::to_string(::getpid());
  try {
    write_lammps_data(s, tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  fs::rename(tmp, out, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw std::runtime_error(out + ": cannot rename " + tmp + " to it: " + ec.message());
  }
}

void run_export(const ExportOptions& o) {
  if (o.checkpoint.empty() == o.job.empty())
    throw std::runtime_error("name the state by --job ID or by --checkpoint FILE (one of them)");
  if (!o.checkpoint.empty() && (std::isfinite(o.target) || !o.db.empty() || !o.file.empty() || !o.workdir.empty()))
    throw std::runtime_error(
        "--checkpoint names the file itself: --target, --db, --campaign and --workdir go with --job");
  const std::string format = !o.format.empty() ? o.format : (fs::path(o.out).extension() == ".data" ? "data" : "dump");
  const fs::path from = state_file(o);
  const checkpoint::Checkpoint c = checkpoint::read_checkpoint(from);
  if (format == "data") write_data_file(c.system, o.out);
  else write_lammps_dump(c.system, o.out);
  std::printf("wrote %s (LAMMPS %s file, step %lld, %zu particles) from %s\n", o.out.c_str(),
              format == "data" ? "data" : "dump", static_cast<long long>(c.system.step), c.system.size(),
              from.string().c_str());
}
}  // namespace

void setup_export(CLI::App& app) {
  auto o = std::make_shared<ExportOptions>();
  CLI::App* sub = app.add_subcommand("export", "Write a saved state as a LAMMPS dump or data file");
  sub->add_option("--job", o->job, "job id (compaction or measurement)");
  sub->add_option("--checkpoint", o->checkpoint, "a checkpoint or target-state file (.h5) instead of --job")
      ->check(CLI::ExistingFile);
  sub->add_option("--target", o->target, "target phi of the campaign (default: the newest checkpoint)")
      ->check(finite_range(0.0, 1.0, true));
  sub->add_option("--out", o->out, "file to write")->required();
  sub->add_option("--format", o->format, "dump (default) or data (default when --out ends in .data)")
      ->check(CLI::IsMember({"dump", "data"}));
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
