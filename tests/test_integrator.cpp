// Velocity Verlet conserves momentum to round-off and energy without
// damping; with damping energy only decreases; the compaction box follows
// L(0) exp(-rate t) from the elapsed time.
#include <catch2/catch.hpp>

#include <omp.h>

#include <cmath>
#include <cstring>
#include <utility>

#include "core/cpu/thread_ranges.hpp"
#include "core/forces/forces.hpp"
#include "core/integrate/explosion_guard.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/measure/thermo.hpp"
#include "scenes.hpp"

using namespace gp;
using namespace gp::test;

namespace {

// A bonded, jiggled lattice with random velocities where contacts happen:
// bonds only to nearest neighbours (within 1.2 d) so next-nearest pairs at
// about 1.41 d collide once things move.
System lively_solid(int n, std::uint64_t seed) {
  System s = cubic_lattice(n, 1.0);
  jiggle(s, 0.2, seed);
  bond_all_within(s, 1.2);
  random_velocities(s, 0.6, seed + 1);
  s.effects = Effects::paper();
  return s;
}

Vec3 momentum(const System& s) {
  Vec3 p{};
  for (const Vec3& v : s.particles.v) p += s.model.mass * v;
  return p;
}

double energy(const System& s, const ForceTally& t) { return measure_thermo(s, t).e_kinetic + t.e_bond + t.e_contact; }

}  // namespace

TEST_CASE("Momentum is conserved to round-off - with damping - contacts and plasticity", "[integrate]") {
  System s = lively_solid(6, 31);
  s.model.eps_p = 0.02;
  // remove the initial drift so that conservation is checked against zero
  const Vec3 p0 = momentum(s);
  for (Vec3& v : s.particles.v) v -= (1.0 / double(s.size())) * p0;
  Integrator integ;
  ForceTally t;
  for (int k = 0; k < 2000; ++k) t = integ.step(s, false);
  const Vec3 p = momentum(s);
  double scale = 0;
  for (const Vec3& v : s.particles.v) scale += norm(v);
  // each step adds at most ~eps * sum|f| dt of rounding; 2000 steps of
  // forces O(1): a bound of 1e-11 per particle-velocity scale is ~100x that
  for (int a = 0; a < 3; ++a) REQUIRE(std::abs(p[a]) < 1e-11 * std::max(1.0, scale));
  REQUIRE(s.bonds.count_activated() > 0);  // the test did exercise plasticity
  REQUIRE(measure_thermo(s, integ.step(s, true)).contacts > 0);
}

namespace {

// Mean energy over the first and the last `window` steps of `steps` steps of
// NVE, after an equilibration (the start is a jiggled lattice, and the mean
// offset of the Verlet oscillation about the shadow energy depends on the
// state, so it must settle first).
std::pair<double, double> nve_drift(System s, double dt, long steps) {
  Integrator integ;
  integ.dt = dt;
  const long equilibrate = long(2000 / dt), window = steps / 20;
  for (long k = 0; k < equilibrate; ++k) integ.step(s, false);
  double first = 0, last = 0;
  for (long k = 1; k <= steps; ++k) {
    const bool a = k <= window, b = k > steps - window;
    const ForceTally t = integ.step(s, a || b);
    if (a || b) (a ? first : last) += energy(s, t) / double(window);
  }
  return {first, last};
}

}  // namespace

TEST_CASE("Without damping - NVE energy does not drift over 1e5 steps at dt = 0.1", "[integrate][long]") {
  System s = lively_solid(5, 41);
  s.effects.damping = false;
  s.effects.plasticity = false;
  SECTION("harmonic bonds (a smooth force field): drift below 2e-4 of the energy") {
    // Velocity Verlet is symplectic: no secular drift for smooth forces; what
    // remains over 1e5 steps is the wandering of the window means (measured:
    // 1.6e-5 relative). Bound: 2e-4, ten times that.
    s.effects.contacts = false;
    s.effects.contact_cubic = false;
    const auto [first, last] = nve_drift(s, 0.1, 100000);
    INFO("E start " << first << " end " << last);
    REQUIRE(std::abs(last - first) < 2e-4 * std::abs(first));
  }
  SECTION("with contacts the kink of k(d - r) at r = d drifts, and the drift vanishes faster than dt^2") {
    // The contact force is continuous at r = d but its derivative jumps
    // there; each contact opening or closing costs the integrator an
    // O(dt^2) energy error of random sign (measured: 0.3-0.4% over 1e5
    // steps at dt = 0.1, 0.08-0.1% at 0.05, 0.007% at 0.025). Bounds: 1% at
    // dt = 0.1, and halving dt at least halves the drift (second order on
    // average; the random walk of the errors makes single runs scatter).
    const auto [f1, l1] = nve_drift(s, 0.1, 100000);
    const auto [f2, l2] = nve_drift(s, 0.05, 200000);
    INFO("dt 0.1: drift " << l1 - f1 << "; dt 0.05: drift " << l2 - f2);
    REQUIRE(std::abs(l1 - f1) < 1e-2 * std::abs(f1));
    REQUIRE(std::abs(l2 - f2) * 2 < std::abs(l1 - f1));
  }
}

TEST_CASE("With damping - energy only decreases", "[integrate]") {
  System s = lively_solid(5, 51);
  Integrator integ;
  double prev = 1e300;
  // sampled every 20 steps (2 tau): damping Gamma = sqrt(k m) removes far more
  // than the O((omega dt)^2) Verlet oscillation between samples
  for (int k = 0; k < 60; ++k) {
    ForceTally t;
    for (int q = 0; q < 20; ++q) t = integ.step(s, q == 19);
    const double e = energy(s, t);
    REQUIRE(e <= prev);
    prev = e;
  }
}

TEST_CASE("The compaction box follows L(0) exp(-rate t) from the elapsed time - to round-off", "[integrate][long]") {
  System s = cubic_lattice(3, 1.5);
  s.effects.bonds = false;
  Integrator integ;
  integ.dt = 0.1;
  const double rate = 1e-9;
  integ.deformation.reference = s.box;
  integ.deformation.compaction = StrainSchedule::constant(rate);
  const double L0 = s.box.lx;
  const std::int64_t steps = 1000000;
  for (std::int64_t k = 0; k < steps; ++k) integ.step(s, false);
  // t = 1e5 tau, strain 1e-4: L = L0 exp(-1e-4), good to a few ulps. A
  // factor multiplied in every step would carry ~1e6 roundings (~1e-10).
  REQUIRE(s.time == double(steps) * 0.1);
  REQUIRE(s.box.lx == Approx(L0 * std::exp(-1e-4)).epsilon(4e-16));
}

TEST_CASE("A piecewise rate schedule integrates to the strain of its segments", "[integrate]") {
  StrainSchedule sch({{1e-3, 0.01}, {1e-2, 0.05}, {1e-1}});
  REQUIRE(sch.strain_at(0.0) == 0.0);
  REQUIRE(sch.strain_at(5.0) == Approx(5e-3).epsilon(1e-15));
  REQUIRE(sch.strain_at(10.0) == Approx(0.01).epsilon(1e-15));
  REQUIRE(sch.strain_at(12.0) == Approx(0.03).epsilon(1e-15));
  REQUIRE(sch.strain_at(14.0 + 1.0) == Approx(0.05 + 0.1).epsilon(1e-14));
  REQUIRE(sch.rate_at(11.0) == 1e-2);
}

TEST_CASE("1 thread and 2 threads give identical bits after 1000 steps of a bonded solid with contacts and plasticity",
          "[integrate][threads]") {
  auto run = [](int threads) {
    omp_set_num_threads(threads);
    // above parallel_min_particles, so that 2 threads really split the blocks
    System s = random_gas(6000, Box::cube(17.5), 61);
    bond_all_within(s, 1.2);
    s.effects = Effects::paper();
    s.model.eps_p = 0.05;
    Integrator integ;
    integ.deformation.reference = s.box;
    integ.deformation.compaction = StrainSchedule::constant(2e-3);  // 0.2 strain in 1000 steps
    s.sort_spatially();
    ForceTally t;
    for (int k = 0; k < 1000; ++k) t = integ.step(s, k == 999);
    return std::make_pair(s, measure_thermo(s, t));
  };
  const int saved = omp_get_max_threads();
  auto [a, ta] = run(1);
  auto [b, tb] = run(2);
  omp_set_num_threads(saved);
  REQUIRE(a.particles.x == b.particles.x);
  REQUIRE(a.particles.v == b.particles.v);
  REQUIRE(a.bonds.e_p == b.bonds.e_p);
  for (int c = 0; c < 6; ++c) REQUIRE(ta.stress.v[c] == tb.stress.v[c]);
  REQUIRE(ta.contacts > 0);
  REQUIRE(ta.frac_plastic > 0.0);
}

namespace {

// Everything a run leaves that a later step or a measurement reads.
void require_same_state(const System& a, const System& b) {
  REQUIRE(a.particles.x == b.particles.x);
  REQUIRE(a.particles.v == b.particles.v);
  REQUIRE(a.particles.f == b.particles.f);
  REQUIRE(a.bonds.e_p == b.bonds.e_p);
  REQUIRE(a.nonaffine == b.nonaffine);
  REQUIRE(std::memcmp(&a.box, &b.box, sizeof(Box)) == 0);
  REQUIRE(a.step == b.step);
  REQUIRE(a.time == b.time);
  REQUIRE(a.contacts.builds == b.contacts.builds);
}

// A bonded gas of 24,000 particles (47 blocks), sorted as jobs sort it:
// large enough that each of two threads has blocks that no other thread
// reads as well as blocks at the threads' boundaries and across the
// periodic faces. Compacted at 2e-3 per tau, so the contact list is rebuilt.
System gas_of_blocks() { return bonded_gas(24000, 27.8, 63); }
Integrator compaction_of(const System& s) {
  Integrator integ;
  integ.deformation.reference = s.box;
  integ.deformation.compaction = StrainSchedule::constant(2e-3);
  return integ;
}

// The blocks of the last force call's ranges that only their own thread's
// sweep reads, and the others.
std::pair<std::size_t, std::size_t> blocks_read_alone(const System& s, int threads) {
  const ThreadRanges& r = thread_ranges(s);
  REQUIRE(r.bounds.size() == std::size_t(threads) + 1);
  REQUIRE(r.readers.first.size() == r.nblocks);
  std::size_t alone = 0, others = 0;
  for (int t = 0; t < threads; ++t)
    for (std::size_t c = r.bounds[t]; c < r.bounds[t + 1]; ++c) {
      if (r.readers.first[c] >= r.bounds[t] && r.readers.last[c] < r.bounds[t + 1]) ++alone;
      else ++others;
    }
  return {alone, others};
}

}  // namespace

TEST_CASE("A run fusing the end of each step with the start of the next gives the bits of stepping one at a time",
          "[integrate][threads]") {
  // A bonded gas compacted by 0.06 in 300 steps: contacts form and the
  // list is rebuilt, bonds yield. Orthogonal boxes fuse; a tilted one
  // (shear) never does, and must agree all the same.
  const int threads = GENERATE(1, 2);
  const bool nonaffine = GENERATE(false, true);
  const int mode = GENERATE(0, 1, 2);  // compaction, none (NVE with damping), compaction and shear
  const auto fold = GENERATE(Integrator::FoldStarts::never, Integrator::FoldStarts::always);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  System s = random_gas(6000, Box::cube(17.5), 61);  // above parallel_min_particles
  bond_all_within(s, 1.2);
  s.effects = Effects::paper();
  s.model.eps_p = 0.05;
  s.sort_spatially();
  random_velocities(s, 0.05, 62);
  if (nonaffine) s.nonaffine.assign(s.size(), Vec3{0, 0, 0});
  Integrator integ;
  integ.deformation.reference = s.box;
  if (mode != 1) integ.deformation.compaction = StrainSchedule::constant(2e-3);
  if (mode == 2) integ.deformation.shear_rate_xy = 2e-3;
  integ.fold_starts = fold;
  INFO("threads " << threads << ", non-affine " << nonaffine << ", mode " << mode << ", fold "
                  << (fold == Integrator::FoldStarts::always));

  System stepped = s, fused = s;
  Integrator by_step = integ, by_run = integ;
  ForceTally ts, tr;
  for (int k = 0; k < 300; ++k) ts = by_step.step(stepped, k == 299);
  // in stretches, as jobs run them between rows
  by_run.run(fused, 120);
  by_run.run(fused, 1);
  tr = by_run.run(fused, 179);
  omp_set_num_threads(saved);
  require_same_state(stepped, fused);
  for (int c = 0; c < 6; ++c) REQUIRE(ts.virial.v[c] == tr.virial.v[c]);
  REQUIRE(ts.e_bond == tr.e_bond);
  REQUIRE(ts.e_contact == tr.e_contact);
  REQUIRE(by_step.end_speed.v2_max == by_run.end_speed.v2_max);
  REQUIRE(by_step.end_speed.step == by_run.end_speed.step);
  REQUIRE(by_step.exact_checks == by_run.exact_checks);
  // all but the last step of each stretch fused, except in the tilted box
  REQUIRE(by_run.fused_steps == (mode == 2 ? 0u : 300u - 3u));
  // and most of those starts ran inside the next force call (the rest, for the contact list's check, before it)
  if (fold == Integrator::FoldStarts::never || mode == 2) REQUIRE(by_run.folded_steps == 0u);
  else REQUIRE(by_run.folded_steps > by_run.fused_steps / 2);
  // without the fold, every fused start was made by the force call before it, after its sweep
  REQUIRE(by_run.made_after_sweep == (fold == Integrator::FoldStarts::never ? by_run.fused_steps : 0u));
  if (mode != 1) REQUIRE(stepped.contacts.builds > 1);  // the list was rebuilt during the run
  REQUIRE(stepped.bonds.count_activated() > 0);
}

TEST_CASE(
    "A step's start folded into the force call moves every block before a sweep reads it - the bits of stepping one at "
    "a time",
    "[integrate][threads]") {
  // Large enough that each of two threads has blocks that no other thread
  // touches (these move inside the sweep, each just before its first
  // reader), as well as those at the threads' boundaries and across the
  // periodic faces (these move first): 24,000 particles in 47 blocks.
  const int threads = GENERATE(1, 2);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  const System s = gas_of_blocks();
  Integrator integ = compaction_of(s);
  integ.fold_starts = Integrator::FoldStarts::always;  // this size would not by default
  REQUIRE(Integrator::step_bytes(s) < fold_beyond_bytes);
  INFO("threads " << threads);

  System stepped = s, folded = s;
  Integrator by_step = integ, by_run = integ;
  const ExplosionGuard guard(s);  // as jobs run
  for (int k = 0; k < 200; ++k) {
    by_step.step(stepped, false);
    guard.require_stable(stepped, by_step);
  }
  by_run.run(folded, 200, &guard);
  omp_set_num_threads(saved);
  require_same_state(stepped, folded);
  REQUIRE(stepped.contacts.builds > 1);  // the list was rebuilt: some starts ran as passes, for the check
  REQUIRE(by_run.fused_steps == 199u);
  REQUIRE(by_run.folded_steps > 150u);
  REQUIRE(by_run.folded_steps < by_run.fused_steps);
  // which blocks moved inside the sweep (read by their own thread alone), in the last force call's ranges
  const auto [inside, first_moved] = blocks_read_alone(folded, threads);
  REQUIRE(inside > 5);
  if (threads == 2) REQUIRE(first_moved > 5);
}

TEST_CASE(
    "A step's start made by the force call after its sweep (blocks no other thread reads first) gives the bits of "
    "stepping one at a time",
    "[integrate][threads]") {
  // The size of the test above: each of two threads has blocks that no
  // other thread reads (these move as soon as its own sweep ends) and
  // blocks at the boundaries and the periodic faces (these move after the
  // barrier). With the guard, nothing moves before every block's preview
  // is in.
  const int threads = GENERATE(1, 2);
  const bool guarded = GENERATE(false, true);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  const System s = gas_of_blocks();
  Integrator integ = compaction_of(s);
  integ.fold_starts = Integrator::FoldStarts::never;
  INFO("threads " << threads << ", guarded " << guarded);

  System stepped = s, made = s;
  Integrator by_step = integ, by_run = integ;
  const ExplosionGuard guard(s);
  for (int k = 0; k < 150; ++k) {
    by_step.step(stepped, false);
    if (guarded) guard.require_stable(stepped, by_step);
  }
  by_run.run(made, 150, guarded ? &guard : nullptr);
  omp_set_num_threads(saved);
  require_same_state(stepped, made);
  REQUIRE(stepped.contacts.builds > 1);
  REQUIRE(by_run.fused_steps == 149u);
  REQUIRE(by_run.made_after_sweep == 149u);
  REQUIRE(by_run.folded_steps == 0u);
  // which blocks moved before the barrier (read by their own thread alone), in the last force call's ranges
  const auto [alone, after_barrier] = blocks_read_alone(made, threads);
  REQUIRE(alone > 5);
  if (threads == 2) REQUIRE(after_barrier > 5);
}
