#include "core/cpu/run.hpp"

#include <omp.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <utility>

#include "core/cpu/forces.hpp"
#include "core/cpu/thread_ranges.hpp"
#include "core/integrate/explosion_guard.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/measure/nonaffine.hpp"
#include "core/state/parallel.hpp"
#include "core/system/system.hpp"

namespace gp {

ForceTally cpu_step_forces(System& s, bool tally) { return cpu_forces(s, ForceRequest{tally}); }

namespace {
// The second half kick, the end of one step (its box change and remap about
// `map`, or none), and the next step's first half kick and drift, for
// particles [i0, i1): the operations of kick, remap_affine and kick_drift
// in their order for each particle, so the same bits. Returns the largest
// |v|^2 after the first kick.
struct StepStart {
  Vec3* x;
  Vec3* v;
  const Vec3* f;
  Vec3* nonaffine;       // or null
  Vec3* nonaffine_comp;  // its compensation (null with it)
  double half, dt;
  // the map's constants, copied out of OrthogonalRemap so that the loop
  // need not reload them after each store to x and v
  double c0x, c0y, c0z, c1x, c1y, c1z, mx, my, mz;
  StepStart(System& s, double half_, double dt_, const OrthogonalRemap& map)
      : x(s.particles.x.data()),
        v(s.particles.v.data()),
        f(s.particles.f.data()),
        nonaffine(s.nonaffine.empty() ? nullptr : s.nonaffine.data()),
        nonaffine_comp(s.nonaffine.empty() ? nullptr : s.nonaffine_comp.data()),
        half(half_),
        dt(dt_),
        c0x(map.c0.x),
        c0y(map.c0.y),
        c0z(map.c0.z),
        c1x(map.c1.x),
        c1y(map.c1.y),
        c1z(map.c1.z),
        mx(map.fx),
        my(map.fy),
        mz(map.fz) {}
};

// How far ahead of its particle the pass below fetches x and v for writing,
// in particles (64: 1.5 KB, 24 lines of each array).
constexpr std::size_t write_ahead = 64;

template <bool Remap, bool Nonaffine>
double kick_remap_kick_drift(const StepStart& a, std::size_t i0, std::size_t i1) {
  const double c0x = a.c0x, c0y = a.c0y, c0z = a.c0z, c1x = a.c1x, c1y = a.c1y, c1z = a.c1z;
  const double mx = a.mx, my = a.my, mz = a.mz, half = a.half, dt = a.dt;
  Vec3* const x = a.x;
  Vec3* const v = a.v;
  const Vec3* const f = a.f;
  Vec3* const na = a.nonaffine;
  Vec3* const nc = a.nonaffine_comp;
  double v2_max = 0.0;
  for (std::size_t i = i0; i < i1; ++i) {
    // x and v are read and then written: fetched for writing, ahead of the
    // loop. A line the hardware prefetcher fetched for reading alone needs
    // a second request to be written, slow where the other core holds a
    // copy (measured on two threads: docs/performance.md).
    const std::size_t ahead = std::min(i + write_ahead, i1 - 1);
    __builtin_prefetch(&x[ahead], 1);
    __builtin_prefetch(&v[ahead], 1);
    if constexpr (Nonaffine) __builtin_prefetch(&na[ahead], 1);
    const double fx = f[i].x, fy = f[i].y, fz = f[i].z;
    // the second half kick, v += half f
    double vx = v[i].x + half * fx, vy = v[i].y + half * fy, vz = v[i].z + half * fz;
    double xx = x[i].x, xy = x[i].y, xz = x[i].z;
    if constexpr (Remap) {  // OrthogonalRemap
      xx = c1x + mx * (xx - c0x);
      xy = c1y + my * (xy - c0y);
      xz = c1z + mz * (xz - c0z);
    }
    // the next step's first half kick and drift
    vx = vx + half * fx;
    vy = vy + half * fy;
    vz = vz + half * fz;
    const double dx = dt * vx, dy = dt * vy, dz = dt * vz;
    x[i].x = xx + dx;
    x[i].y = xy + dy;
    x[i].z = xz + dz;
    v[i].x = vx;
    v[i].y = vy;
    v[i].z = vz;
    if constexpr (Nonaffine) {
      add_compensated(na[i], nc[i], dx, dy, dz);
    }
    v2_max = std::max(v2_max, vx * vx + vy * vy + vz * vz);  // norm2
  }
  return v2_max;
}

using StartRange = double (*)(const StepStart&, std::size_t, std::size_t);
StartRange start_range(bool remap, bool nonaffine) {
  if (nonaffine) return remap ? &kick_remap_kick_drift<true, true> : &kick_remap_kick_drift<false, true>;
  return remap ? &kick_remap_kick_drift<true, false> : &kick_remap_kick_drift<false, false>;
}

// The same as a pass of its own. Each thread takes the particles of its
// range in the force call (ThreadRanges, which follows the threads'
// measured speeds): it integrates the forces it summed and drifts the
// positions its sweep reads first, and a slower core gets fewer particles
// here too. Each particle's operations are its own, so the split changes
// no bit.
double start_pass(System& s, const StepStart& a, StartRange range) {
  const std::size_t n = s.size();
  const ThreadRanges& ranges = thread_ranges(std::as_const(s));
  double v2_max = 0.0;
#pragma omp parallel reduction(max : v2_max) if (n >= parallel_min_particles)
  {
    const auto [i0, i1] = ranges.particles(n, std::size_t(omp_get_thread_num()), std::size_t(omp_get_num_threads()));
    v2_max = range(a, i0, i1);
  }
  return v2_max;
}

// The same folded into the next force call (FoldedStart).
template <bool Remap, bool Nonaffine>
void start_block(const void* context, std::size_t i0, std::size_t i1) {
  kick_remap_kick_drift<Remap, Nonaffine>(*static_cast<const StepStart*>(context), i0, i1);
}
template <bool Remap, bool Nonaffine>
double start_after(const void* context, std::size_t i0, std::size_t i1) {
  return kick_remap_kick_drift<Remap, Nonaffine>(*static_cast<const StepStart*>(context), i0, i1);
}
NextStart made_after(const StepStart& a, bool remap, bool verdict) {
  using Apply = double (*)(const void*, std::size_t, std::size_t);
  const Apply apply = a.nonaffine ? (remap ? &start_after<true, true> : &start_after<false, true>)
                                  : (remap ? &start_after<true, false> : &start_after<false, false>);
  return {apply, &a, verdict};
}
FoldedStart folded(const StepStart& a, bool remap) {
  using Apply = void (*)(const void*, std::size_t, std::size_t);
  const Apply apply = a.nonaffine ? (remap ? &start_block<true, true> : &start_block<false, true>)
                                  : (remap ? &start_block<true, false> : &start_block<false, false>);
  return {apply, &a};
}
}  // namespace

ForceTally cpu_run(System& s, Integrator& integ, std::int64_t steps, const ExplosionGuard* guard) {
  ensure_nonaffine_comp(s);
  // the integrator's members, by the names the steps below use
  const double dt = integ.dt;
  const Deformation& deformation = integ.deformation;
  Integrator::DriftBound& drift_bound = integ.drift_bound;
  auto setup = [&](System& sys) { verlet::setup(sys, integ, &cpu_step_forces); };
  ForceTally t;
  if (steps <= 0) return t;
  setup(s);
  const bool fold =
      integ.fold_starts == Integrator::FoldStarts::always ||
      (integ.fold_starts == Integrator::FoldStarts::beyond_cache && Integrator::step_bytes(s) > fold_beyond_bytes);
  const double half = 0.5 * dt / s.model.mass;
  double v2_max = verlet::kick_drift(s, half, dt);
  // the start of the next step when it is to be folded into its force call
  std::optional<StepStart> start;
  FoldedStart folded_start{};
  bool bound_checked = false;      // the contact list's check for this step's drift is made
  std::optional<StepStart> after;  // the start of the next step when the force call makes it (NextStart)
  for (std::int64_t k = 0; k < steps; ++k) {
    const bool last = k + 1 == steps;
    if (!bound_checked) verlet::ensure_contacts_bounded(s, integ, dt * std::sqrt(v2_max));
    bound_checked = false;
    // The end of this step and the start of the next run as one pass when
    // nothing has to look at the state in between: not the last step, a
    // guard that will find the step sound (it judges what the kick will
    // find, known from the preview), and a box change without tilt (so no
    // flip, after which step() would rebuild and recompute at the next
    // step's start). All but the guard's verdict is known before the force
    // call.
    const std::int64_t next_step = s.step + 1;
    const double next_time = s.time_origin + double(next_step - s.step_origin) * dt;
    Box next = s.box;
    bool fuse = !last && s.forces_current && (!s.effects.contacts || s.contacts.valid());
    if (fuse && deformation.active()) {
      next = deformation.current_box(next_time);
      fuse = s.box.orthogonal() && next.orthogonal();
    }
    const bool remap = deformation.active();
    // without the fold, the force call makes the next start itself
    NextStart next_start{};
    if (fuse && !fold) {
      after.emplace(s, half, dt, OrthogonalRemap(s.box, next));
      next_start = made_after(*after, remap, guard != nullptr);
    }
    KickPreview preview{half, guard ? guard->v2_limit(dt) : DBL_MAX, fold};
    t = cpu_forces(s, {last && integ.tally_last, BondPath::once, guard || fold ? &preview : nullptr,
                       start ? &folded_start : nullptr, after ? &next_start : nullptr});
    if (start) ++integ.folded_steps;
    start.reset();
    fuse = fuse && (guard == nullptr || preview.sound);
    if (next_start.made && !fuse) throw std::logic_error("Integrator::run: a start made for an unsound step");
    if (!fuse) {
      after.reset();
      integ.finish_step(s, half);
      if (guard) guard->require_stable(s, integ);
      if (!last) {
        setup(s);
        v2_max = verlet::kick_drift(s, half, dt);
      }
      continue;
    }
    const StartRange range = start_range(remap, !s.nonaffine.empty());
    if (!fold) {
      if (next_start.made) {
        v2_max = next_start.v2_max;
        ++integ.made_after_sweep;
      } else {
        v2_max = start_pass(s, *after, range);
      }
      after.reset();
    } else {
      start.emplace(s, half, dt, OrthogonalRemap(s.box, next));
    }
    ++integ.fused_steps;
    s.step = next_step;
    // no record of the speeds (the preview tells only that the step was
    // sound): a guard asked about this state would pass over v
    integ.end_speed = Integrator::EndSpeed{};
    s.time = next_time;
    s.box = next;
    drift_bound.step = s.step;
    drift_bound.box = s.box;
    // The pass's drift is known from the preview (the same expression, so
    // the same bits): when the bound spares the contact list's check, the
    // pass folds into the next force call; else it runs now, for the check.
    if (!fold) continue;
    bound_checked = true;
    if (verlet::check_spared(s, integ, dt * std::sqrt(preview.v2_next))) {
      folded_start = folded(*start, remap);
    } else {
      start_pass(s, *start, range);
      start.reset();
      verlet::exact_check(s, integ);
    }
  }
  return t;
}

}  // namespace gp
