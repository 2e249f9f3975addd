#include "campaign/run/measure_job.hpp"

#include <optional>

#include "campaign/checkpoint/checkpoint_set.hpp"
#include "campaign/run/compaction.hpp"
#include "campaign/run/state_files.hpp"
#include "core/backend/backend.hpp"
#include "core/io/lammps_dump.hpp"
#include "core/measure/bond_strain.hpp"
#include "core/measure/moduli.hpp"
#include "core/measure/packing_fraction.hpp"
#include "core/measure/thermo.hpp"

namespace gp::run {

namespace fs = std::filesystem;
using campaign::PlannedJob;
using checkpoint::Checkpoint;

JobOutcome run_measurement(const JobContext& ctx, const PlannedJob& job) {
  const campaign::Variant& var = ctx.spec->variants.at(job.variant);
  const campaign::MeasureSpec& m = var.measure;
  const fs::path in = target_path(ctx.workdir, job.parent, job.target_phi);
  JobOutcome out;
  const std::string target = std::to_string(job.target_phi);
  auto fail = [&](const std::string& e) {
    out.status = store::JobStatus::failed;
    out.error = e;
    return out;
  };
  // What the (done) compaction knows of this target, from its final
  // checkpoint: whether it wrote the state, at which step, how far it got.
  const PlannedJob* comp = ctx.plan ? ctx.plan->find(job.parent) : nullptr;
  std::optional<Checkpoint> last;
  if (comp)
    last = checkpoint::CheckpointSet(checkpoint_dir(ctx.workdir), comp->id)
               .latest_good([&](const Checkpoint& c) { return c.extra.job_params == comp->canonical; })
               .checkpoint;
  bool was_written = false;      // the compaction wrote this target's state
  std::int64_t written_at = -1;  // at the row of this step (-1: not known, a resume of a checkpoint before issue 25)
  if (last)
    if (const auto w = last->extra.values.find(target_key(job.target_phi)); w != last->extra.values.end()) {
      was_written = true;
      written_at = std::int64_t(w->second);
    }

  // The input: it reads back, it is this compaction's, and its step is the one recorded.
  std::optional<Checkpoint> input;
  std::string why = "missing";
  if (fs::exists(in)) {
    try {
      Checkpoint c = checkpoint::read_checkpoint(in);
      if (comp && c.extra.job_params != comp->canonical) why = "the state of another job";
      else if (written_at >= 0 && c.system.step != written_at)
        why = "the state at step " + std::to_string(c.system.step) + ", not the target's step " +
              std::to_string(written_at);
      else input = std::move(c);
    } catch (const checkpoint::CheckpointError& e) {
      why = e.what();
    }
  }
  if (!input) {
    if (last && !was_written) {
      const checkpoint::CheckpointExtra& x = last->extra;
      if (x.values.count("phi_max")) {
        const double reached = x.values.at("phi_max");
        if (job.target_phi <= reached)
          return fail("no state at phi " + target + " to measure: compaction " + job.parent +
                      " had already passed it (up to phi " + std::to_string(reached) +
                      ") when the target was added to the campaign");
        return fail("compaction " + job.parent + " never reached phi " + target + " (it stopped at phi " +
                    std::to_string(reached) + "): no state to measure");
      }
      if (!fs::exists(in))  // a checkpoint from before issue 25: it does not say
        return fail("compaction " + job.parent + " never reached phi " + target +
                    " (its stop condition came first, or the target was added after it finished: no state to measure)");
    }
    if (!comp)
      return fail("target state " + in.string() + " is " + why + " and compaction " + job.parent +
                  " is not in the plan");
    // The compaction wrote this state and it is lost: computed again, with
    // the bits of the first time (the trajectory is deterministic), from the
    // compaction's newest checkpoint before that row or from step 0.
    ctx.sink->log_event(store::Level::warn,
                        "target state " + in.string() + " is " + why + ": recomputing it from compaction " + job.parent,
                        job.id);
    TargetRecompute rc;
    rc.target = job.target_phi;
    rc.before_step = written_at;
    rc.out = in;
    const JobOutcome r = run_compaction(ctx, *comp, &rc);
    out.particle_steps += r.particle_steps;
    if (r.status != store::JobStatus::done) return r;
    if (!rc.written)
      return fail("recomputing compaction " + job.parent + " did not reach phi " + target +
                  " again: no state to measure");
    input = checkpoint::read_checkpoint(in);
  }
  const Checkpoint& c = *input;
  const System& s = c.system;

  store::MeasurementRow row;
  row.job_id = job.rows_by_measurement ? job.id : job.parent;
  row.target_phi = job.target_phi;
  row.step = s.step;
  row.strain = c.extra.deformation.strain_at(s.time);

  PhiOptions po;
  po.points = std::size_t(m.phi_points);
  po.sampler = m.phi_sampler == campaign::Sampler::sobol ? PhiOptions::Sampler::sobol : PhiOptions::Sampler::random;
  po.seed = campaign::fnv1a64(job.id);
  const PhiResult phi = measure_phi(s, po);
  row.phi = phi.phi;
  row.phi_err = phi.phi_err;
  row.phi_points = std::int64_t(phi.points);

  {
    System copy = s;
    row.pressure = measure_thermo(copy, compute_forces(copy, true)).pressure;
  }
  if (m.moduli) {
    ModuliOptions mo;
    mo.bulk_strain = m.bulk_strain;
    mo.shear_strain = m.shear_strain;
    mo.dt = var.protocol.dt;
    const ModuliResult r = measure_moduli(s, mo);
    out.particle_steps += std::int64_t(s.size()) * (r.steps_bulk + r.steps_shear);
    row.K_P = r.K_P;
    row.K_P_err = r.K_P_err;
    row.G_P = r.G_P;
    row.G_P_err = r.G_P_err;
    row.nu_P = r.nu_P;
    row.nu_P_err = r.nu_P_err;
  }
  StrainHistogramOptions ho;
  const bool log = m.strain_spacing == campaign::Spacing::log;
  if (log) {
    ho.log_bins = std::size_t(m.strain_bins);
    ho.log_min = m.strain_lo;
    ho.log_max = m.strain_hi;
  } else {
    ho.linear_bins = std::size_t(m.strain_bins);
    ho.linear_min = m.strain_lo;
    ho.linear_max = m.strain_hi;
  }
  const BondStrainStats bs = bond_strain_stats(s, ho);
  row.frac_plastic = bs.frac_plastic;
  row.mean_strain = bs.mean;
  row.rms_strain = bs.rms;
  row.max_strain = bs.max;
  if (m.strains) {
    auto put = [&](store::HistogramKind kind, const StrainHistogram& h) {
      store::HistogramRow hr;
      hr.job_id = job.rows_by_measurement ? job.id : job.parent;
      hr.target_phi = job.target_phi;
      hr.kind = kind;
      hr.edges = h.edges;
      hr.counts.assign(h.counts.begin(), h.counts.end());
      ctx.sink->insert_histogram(hr);
    };
    if (log) {
      put(store::HistogramKind::compression, bs.compression);
      put(store::HistogramKind::tension, bs.tension);
    } else {
      put(store::HistogramKind::linear, bs.linear);
    }
  }
  if (m.snapshot) {
    const fs::path snap = snapshot_path(ctx.workdir, job.parent, job.target_phi);
    fs::create_directories(snap.parent_path());
    write_lammps_dump(s, snap.string());
    record_artifact(*ctx.sink, store::ArtifactKind::snapshot, job.parent, snap, job.target_phi, s.step);
  }
  ctx.sink->insert_measurement(row);
  store::CheckpointRow cr;  // the measurement's input, so `grainpress export` finds it
  cr.job_id = job.id;
  cr.step = s.step;
  cr.time = s.time;
  cr.strain = row.strain;
  cr.max_strain = c.extra.max_bond_strain;
  cr.path = fs::absolute(in).string();
  ctx.sink->insert_checkpoint(cr);
  return out;
}

}  // namespace gp::run
