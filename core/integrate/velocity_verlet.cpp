#include "core/integrate/velocity_verlet.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>

#include "core/measure/nonaffine.hpp"
#include "core/state/parallel.hpp"
#include "core/system/system.hpp"

namespace gp {

namespace {
void build_contacts(System& s) {
  s.contacts.cutoff = s.model.d;
  s.contacts.build(s.particles, &s.bonds, s.box);
}

void ensure_contacts(System& s) {
  if (!s.effects.contacts) return;
  if (s.contacts.needs_rebuild(s.particles, s.box)) build_contacts(s);
}

// An upper bound on the spectral norm of h_a h_b^-1 (the map of a
// displacement in fractional coordinates measured in box b to box a): the
// largest ratio of edges for orthogonal boxes, else 1 + ||h_a h_b^-1 - I||_F.
// The factor 1 + 1e-12 covers the round-off of computing it (entries of
// order 1, a few operations each).
double stretch_bound(const Box& a, const Box& b) {
  double norm;
  if (a.orthogonal() && b.orthogonal()) {
    norm = std::max({a.lx / b.lx, a.ly / b.ly, a.lz / b.lz});
  } else {
    double frob2 = 0.0;
    const Vec3 e[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    for (const Vec3& u : e) {
      const double sz = u.z / b.lz, sy = (u.y - b.yz * sz) / b.ly, sx = (u.x - b.xy * sy - b.xz * sz) / b.lx;
      frob2 += norm2(a.h_times({sx, sy, sz}) - u);
    }
    norm = 1.0 + std::sqrt(frob2);
  }
  return norm * (1.0 + 1e-12);
}

// The round-off a step adds to a displacement (the drift's addition, the
// remap's few operations, each within a few ulps of the largest coordinate
// a particle can have), and that of the exact check itself (the fractional
// coordinates and back): generous multiples of DBL_EPSILON times that
// coordinate.
double largest_coordinate(const Box& b, double reach) {
  return std::max({std::fabs(b.lo.x), std::fabs(b.lo.y), std::fabs(b.lo.z)}) + b.lx + b.ly + b.lz + std::fabs(b.xy) +
         std::fabs(b.xz) + std::fabs(b.yz) + reach;
}
constexpr double step_round_off = 64 * DBL_EPSILON;
constexpr double check_round_off = 256 * DBL_EPSILON;

bool same_box(const Box& a, const Box& b) { return std::memcmp(&a, &b, sizeof(Box)) == 0; }

}  // namespace

// The rebuild decision of ensure_contacts after a drift in which no
// particle moved more than `drift`, sparing the exact check when the bound
// shows it would not fire. A bound that holds (b.moved >= the exact check's
// largest displacement, within its round-off) and the criterion's
// monotonicity in the displacement make the decisions those of checking
// every step.
//
// In two parts: whether the bound spares the check (true also without
// contacts: nothing to check), which needs only the drift, not the moved
// positions, and the exact check.
bool verlet::bound_holds(const System& s, const Integrator& integ) {
  const Integrator::DriftBound& b = integ.drift_bound;
  const ContactList& c = s.contacts;
  return b.system == &s && b.positions == s.particles.x.data() && b.step == s.step && b.generation == c.generation &&
         same_box(b.box, s.box) && c.valid() && c.s_ref.size() == s.size();
}

bool verlet::check_spared(System& s, Integrator& integ, double drift) {
  if (!s.effects.contacts) return true;
  Integrator::DriftBound& b = integ.drift_bound;
  ContactList& c = s.contacts;
  const double x_max = largest_coordinate(s.box, c.cutoff + c.skin);
  if (!bound_holds(s, integ)) return false;
  // the drift, in box s.box, measured in b.ref: |h_ref h^-1 dx| <= ||h_ref h^-1|| |dx|
  b.moved += stretch_bound(b.ref, s.box) * (drift * (1.0 + 1e-12) + step_round_off * x_max);
  const double bound = stretch_bound(s.box, b.ref) * b.moved + check_round_off * x_max;
  return !c.rebuild_due(bound, s.box);
}

void verlet::exact_check(System& s, Integrator& integ) {
  ContactList& c = s.contacts;
  ++integ.exact_checks;
  if (!c.valid() || c.s_ref.size() != s.size()) {
    build_contacts(s);
    checked(s, integ, 0.0, true);
  } else {
    const double moved = c.max_displacement(s.particles, s.box);
    const bool rebuild = c.rebuild_due(moved, s.box);
    if (rebuild) build_contacts(s);
    checked(s, integ, moved, rebuild);
  }
}

void verlet::checked(System& s, Integrator& integ, double moved, bool rebuilt) {
  Integrator::DriftBound& b = integ.drift_bound;
  const ContactList& c = s.contacts;
  const double x_max = largest_coordinate(s.box, c.cutoff + c.skin);
  b.moved = rebuilt ? 0.0 : moved + check_round_off * x_max;
  b.system = &s;
  b.positions = s.particles.x.data();
  b.generation = c.generation;
  b.ref = s.box;
}

void verlet::ensure_contacts_bounded(System& s, Integrator& integ, double drift) {
  if (!check_spared(s, integ, drift)) exact_check(s, integ);
}

void verlet::setup(System& s, Integrator& integ, ForceCall forces) {
  if (s.clock_dt != integ.dt) {
    s.step_origin = s.step;
    s.time_origin = s.time;
    s.clock_dt = integ.dt;
  }
  if (s.forces_current && (!s.effects.contacts || s.contacts.valid())) return;
  ensure_contacts(s);
  forces(s, false);
  s.forces_current = true;
}

double verlet::kick_drift(System& s, double half, double dt) {
  Particles& p = s.particles;
  const std::size_t n = p.size();
  double v2_max = 0.0;
  if (s.nonaffine.empty()) {
#pragma omp parallel for simd schedule(static) reduction(max : v2_max) if (n >= parallel_min_particles)
    for (std::size_t i = 0; i < n; ++i) {
      p.v[i] += half * p.f[i];
      p.x[i] += dt * p.v[i];
      v2_max = std::max(v2_max, norm2(p.v[i]));
    }
  } else {
    ensure_nonaffine_comp(s);
#pragma omp parallel for simd schedule(static) reduction(max : v2_max) if (n >= parallel_min_particles)
    for (std::size_t i = 0; i < n; ++i) {
      p.v[i] += half * p.f[i];
      const Vec3 dx = dt * p.v[i];
      p.x[i] += dx;
      add_compensated(s.nonaffine[i], s.nonaffine_comp[i], dx.x, dx.y, dx.z);
      v2_max = std::max(v2_max, norm2(p.v[i]));
    }
  }
  return v2_max;
}

void Integrator::finish_step(System& s, double half) {
  Particles& p = s.particles;
  const std::size_t n = p.size();
  // second half kick, and the speeds the explosion guard tests
  double v2_end = 0.0;
  int non_finite = 0;
#pragma omp parallel for simd schedule(static) reduction(max       \
                                                         : v2_end) \
    reduction(|                                                    \
              : non_finite) if (n >= parallel_min_particles)
  for (std::size_t i = 0; i < n; ++i) {
    p.v[i] += half * p.f[i];
    const double v2 = norm2(p.v[i]);
    v2_end = std::max(v2_end, v2);
    non_finite |= !(v2 <= DBL_MAX);
  }
  ++s.step;
  end_speed = {&s, p.v.data(), s.step, v2_end, non_finite != 0};
  s.time = s.time_origin + double(s.step - s.step_origin) * dt;
  // box deformation at the end of the step
  if (deformation.active()) {
    Box next = deformation.current_box(s.time);
    remap_affine(s, s.box, next);
    if (deformation.flip(next)) s.contacts.invalidate();
    s.box = next;
  }
  drift_bound.step = s.step;
  drift_bound.box = s.box;
}

ForceTally verlet::step(System& s, Integrator& integ, bool tally, ForceCall forces) {
  setup(s, integ, forces);
  const double half = 0.5 * integ.dt / s.model.mass;
  const double v2_max = kick_drift(s, half, integ.dt);
  ensure_contacts_bounded(s, integ, integ.dt * std::sqrt(v2_max));
  const ForceTally t = forces(s, tally);
  integ.finish_step(s, half);
  return t;
}

std::size_t Integrator::step_bytes(const System& s) {
  return s.size() * 3 * sizeof(Vec3) + s.bonds.half.size() * (sizeof(std::uint64_t) + 2 * sizeof(double)) +
         (s.effects.contacts ? s.contacts.entries.size() * sizeof(ContactEntry) : 0);
}

}  // namespace gp
