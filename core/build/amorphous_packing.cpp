#include "core/build/amorphous_packing.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "core/backend/backend.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/measure/thermo.hpp"

namespace gp {

void insert_random(System& s, std::size_t n, BuildRng& rng) {
  for (std::size_t i = 0; i < n; ++i) {
    const double a = rng.uniform(), b = rng.uniform(), c = rng.uniform();
    s.particles.add(std::int64_t(s.size() + 1), s.box.to_cartesian({a, b, c}));
  }
  s.contacts.invalidate();
  s.forces_current = false;
}

double pressure_now(System& s) {
  refresh_contacts(s);
  return measure_thermo(s, compute_forces(s, true)).pressure;
}

std::int64_t quench(System& s, const AmorphousOptions& o, double* max_f) {
  if (o.method == QuenchMethod::fire) {
    const bool drag = s.effects.drag;
    s.effects.drag = false;
    const FireResult r = fire_minimise(s, o.fire);
    s.effects.drag = drag;
    if (max_f) *max_f = r.max_force;
    return r.steps;
  }
  // damped dynamics: velocity Verlet with drag until KE/N < ke_tol
  const bool drag = s.effects.drag;
  const double c = s.model.drag;
  s.effects.drag = true;
  s.model.drag = o.drag;
  s.forces_current = false;
  Integrator integ;
  integ.dt = 0.1;
  const double n = double(std::max<std::size_t>(1, s.size()));
  std::int64_t steps = 0;
  constexpr std::int64_t chunk = 100;
  for (;;) {
    integ.run(s, chunk);
    steps += chunk;
    const double ke = 0.5 * kinetic_tensor(s).trace();
    if (ke / n < o.ke_tol) break;
    if (steps >= o.max_steps)
      throw std::runtime_error("damped quench: kinetic energy per particle still " + std::to_string(ke / n) +
                               " k d^2 after " + std::to_string(steps) + " steps (threshold " +
                               std::to_string(o.ke_tol) + ")");
  }
  for (Vec3& v : s.particles.v) v = {0, 0, 0};
  s.effects.drag = drag;
  s.model.drag = c;
  s.forces_current = false;
  refresh_contacts(s);
  compute_forces(s, false);
  if (max_f) *max_f = max_force(s);
  return steps;
}

System amorphous_packing(const AmorphousOptions& o, BuildReport* report) {
  if (!(o.side > 0) || !std::isfinite(o.side)) throw std::invalid_argument("amorphous packing: side must be positive");
  if (!(o.number_density > 0)) throw std::invalid_argument("amorphous packing: number density must be positive");
  System s;
  s.box = Box::cube(o.side);
  s.effects = Effects{};
  s.effects.contacts = true;  // harmonic k (d - r) between all pairs: no bonds, no cubic term
  const double volume = o.side * o.side * o.side;
  const std::size_t n = std::size_t(std::llround(o.number_density * volume));
  BuildRng rng(o.seed);
  insert_random(s, n, rng);
  double fmax = 0.0;
  const std::int64_t steps = quench(s, o, &fmax);
  const double P = pressure_now(s);  // velocities are zero: virial only
  s.forces_current = false;
  if (report) {
    report->particles = n;
    report->bonds = 0;
    report->bonds_per_particle = 0.0;
    report->phi = double(n) * (M_PI / 6.0) * s.model.d * s.model.d * s.model.d / volume;
    report->phi_method = "N (pi/6) d^3 / V (overlaps counted twice)";
    report->pressure = P;
    report->quench_steps = steps;
    report->max_force = fmax;
  }
  return s;
}

}  // namespace gp
