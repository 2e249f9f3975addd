#include "core/state/parallel.hpp"
#include "core/integrate/velocity_verlet.hpp"

#include "core/forces/forces.hpp"
#include "core/state/system.hpp"

namespace gp {

namespace {
void ensure_contacts(System& s) {
  if (!s.effects.contacts) return;
  if (s.contacts.needs_rebuild(s.particles, s.box)) {
    s.contacts.cutoff = s.model.d;
    s.contacts.build(s.particles, &s.bonds, s.box);
  }
}
}  // namespace

void Integrator::setup(System& s) {
  if (s.clock_dt != dt) {
    s.step_origin = s.step;
    s.time_origin = s.time;
    s.clock_dt = dt;
  }
  if (s.forces_current && (!s.effects.contacts || s.contacts.valid())) return;
  ensure_contacts(s);
  compute_forces(s, false);
  s.forces_current = true;
}

ForceTally Integrator::step(System& s, bool tally) {
  setup(s);
  Particles& p = s.particles;
  const std::size_t n = p.size();
  const double half = 0.5 * dt / s.model.mass;
  // half kick and drift
  if (s.nonaffine.empty()) {
#pragma omp parallel for schedule(static) if (n >= parallel_min_particles)
    for (std::size_t i = 0; i < n; ++i) {
      p.v[i] += half * p.f[i];
      p.x[i] += dt * p.v[i];
    }
  } else {
#pragma omp parallel for schedule(static) if (n >= parallel_min_particles)
    for (std::size_t i = 0; i < n; ++i) {
      p.v[i] += half * p.f[i];
      const Vec3 dx = dt * p.v[i];
      p.x[i] += dx;
      s.nonaffine[i] += dx;
    }
  }
  ensure_contacts(s);
  const ForceTally t = compute_forces(s, tally);
  // second half kick
#pragma omp parallel for schedule(static) if (n >= parallel_min_particles)
  for (std::size_t i = 0; i < n; ++i) p.v[i] += half * p.f[i];
  ++s.step;
  s.time = s.time_origin + double(s.step - s.step_origin) * dt;
  // box deformation at the end of the step
  if (deformation.active()) {
    Box next = deformation.current_box(s.time);
    remap_affine(s, s.box, next);
    if (deformation.flip(next)) s.contacts.invalidate();
    s.box = next;
  }
  return t;
}

ForceTally Integrator::run(System& s, std::int64_t steps) {
  ForceTally t;
  for (std::int64_t k = 0; k < steps; ++k) t = step(s, k + 1 == steps);
  return t;
}

}  // namespace gp
