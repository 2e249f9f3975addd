#include "core/build/fire.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/backend/backend.hpp"
#include "core/system/system.hpp"

namespace gp {

void refresh_contacts(System& s) {
  if (!s.effects.contacts) return;
  if (s.contacts.needs_rebuild(s.particles, s.box)) {
    s.contacts.cutoff = s.model.d;
    s.contacts.build(s.particles, &s.bonds, s.box);
  }
}

// Largest |f|; NaN if any force is not finite (std::max would drop a NaN and
// let a blown-up minimisation report convergence).
double max_force(const System& s) {
  double m2 = 0.0;
  for (const Vec3& f : s.particles.f) {
    const double f2 = norm2(f);
    if (!std::isfinite(f2)) return std::numeric_limits<double>::quiet_NaN();
    m2 = std::max(m2, f2);
  }
  return std::sqrt(m2);
}

FireResult fire_minimise(System& s, const FireOptions& o) {
  Particles& p = s.particles;
  const std::size_t n = p.size();
  const double inv_m = 1.0 / s.model.mass;
  for (Vec3& v : p.v) v = {0, 0, 0};
  refresh_contacts(s);
  compute_forces(s, false);

  FireResult r;
  double dt = o.dt_start, alpha = o.alpha_start;
  int n_positive = 0;
  r.max_force = max_force(s);
  // Reductions are serial, in particle order: the same bits for any thread count.
  while (!(r.max_force < o.f_tol)) {  // NaN stays in the loop and is refused below
    if (!std::isfinite(r.max_force))
      throw std::runtime_error("FIRE went non-finite after " + std::to_string(r.steps) +
                               " steps (timestep beyond the stability limit? with pair damping on, velocity Verlet "
                               "is stable only below ~0.18 tau on a bonded solid; FireOptions::dt_max is " +
                               std::to_string(o.dt_max) + " tau)");
    if (r.steps >= o.max_steps)
      throw std::runtime_error("FIRE did not converge in " + std::to_string(o.max_steps) + " steps (max |f| = " +
                               std::to_string(r.max_force) + " k d, tolerance " + std::to_string(o.f_tol) + ")");
    // FIRE mixing on the current velocities and forces: P = F.v
    double P = 0.0, vv = 0.0, ff = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      P += dot(p.f[i], p.v[i]);
      vv += norm2(p.v[i]);
      ff += norm2(p.f[i]);
    }
    if (P > 0.0) {
      const double scale = alpha * std::sqrt(vv / ff);
      for (std::size_t i = 0; i < n; ++i) p.v[i] = (1.0 - alpha) * p.v[i] + scale * p.f[i];
      if (++n_positive > o.n_min) {
        dt = std::min(dt * o.f_inc, o.dt_max);
        alpha *= o.f_alpha;
      }
    } else {
      n_positive = 0;
      dt *= o.f_dec;
      alpha = o.alpha_start;
      for (Vec3& v : p.v) v = {0, 0, 0};
    }
    // velocity Verlet step, no particle moving more than max_move
    const double half = 0.5 * dt * inv_m;
    double vmax2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      p.v[i] += half * p.f[i];
      vmax2 = std::max(vmax2, norm2(p.v[i]));
    }
    const double move = dt * std::sqrt(vmax2);
    const double cap = move > o.max_move ? o.max_move / move : 1.0;
    for (std::size_t i = 0; i < n; ++i) p.x[i] += (cap * dt) * p.v[i];
    refresh_contacts(s);
    compute_forces(s, false);
    for (std::size_t i = 0; i < n; ++i) p.v[i] += half * p.f[i];
    ++r.steps;
    r.max_force = max_force(s);
  }
  for (Vec3& v : p.v) v = {0, 0, 0};
  s.forces_current = true;
  r.converged = true;
  return r;
}

}  // namespace gp
