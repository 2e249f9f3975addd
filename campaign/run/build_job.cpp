#include "campaign/run/build_job.hpp"

#include "campaign/checkpoint/checkpoint.hpp"
#include "campaign/run/state_files.hpp"
#include "core/build/bulk_solid.hpp"
#include "core/build/grain_packing.hpp"
#include "core/io/lammps_data.hpp"

namespace gp::run {

namespace fs = std::filesystem;
using campaign::PlannedJob;
using checkpoint::CheckpointExtra;

JobOutcome run_build(const JobContext& ctx, const PlannedJob& job) {
  const fs::path out = scene_path(ctx.workdir, job.id);
  if (fs::exists(out)) {
    try {
      if (checkpoint::read_checkpoint(out).extra.job_params == job.canonical) return {};
    } catch (const checkpoint::CheckpointError& e) {
      ctx.sink->log_event(store::Level::warn, std::string("scene file rejected, rebuilding: ") + e.what(), job.id);
    }
  }
  const campaign::SceneSpec& sc = ctx.spec->variants.at(job.variant).scene;
  System s;
  switch (sc.kind) {
    case campaign::SceneKind::grains: {
      GrainPackingOptions o;
      o.grains = std::size_t(sc.grains.count);
      o.radius = sc.grains.radius;
      o.seed = job.seed;
      o.p_target = 2.0 * sc.grains.jamming_pressure;  // P R / k  ->  P (2R) / k, the builder's unit
      o.grain.packing.number_density = sc.grains.solid.phi_insert * 6.0 / 3.14159265358979323846;
      if (!sc.grains.smooth || sc.grains.solid.bond_cutoff != 1.5)
        ctx.sink->log_event(store::Level::warn,
                            "grains.smooth = false and solid.bond_cutoff != 1.5 are not supported by the builder yet: "
                            "built smoothed, bonds within 1.5 d",
                            job.id);
      s = grain_packing(o);
      break;
    }
    case campaign::SceneKind::bulk: {
      AmorphousOptions o;
      o.side = sc.bulk.side;
      o.seed = job.seed;
      o.number_density = sc.bulk.solid.phi_insert * 6.0 / 3.14159265358979323846;
      s = bulk_solid(o);
      break;
    }
    case campaign::SceneKind::from_data: s = read_lammps_data(sc.from_data.path); break;
  }
  s.sort_spatially();
  s.step = 0;
  s.time = 0;
  s.step_origin = 0;
  s.time_origin = 0;
  s.clock_dt = 0;
  s.nonaffine.clear();
  s.nonaffine_comp.clear();
  s.forces_current = false;
  s.particles.v.assign(s.size(), Vec3{0, 0, 0});
  s.contacts.invalidate();
  CheckpointExtra extra;
  extra.job_params = job.canonical;
  write_replacing(ctx, out, s, extra);
  record_artifact(*ctx.sink, store::ArtifactKind::scene, job.id, out, NAN, 0);
  JobOutcome r;
  r.particle_steps = 0;
  return r;
}

}  // namespace gp::run
