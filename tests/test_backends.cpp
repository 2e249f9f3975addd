// The backend seam (core/backend/backend.hpp): one body, run against every
// backend, asserts the bits of the reference's. The reference computes every
// bond in both rows and steps one plain velocity Verlet step at a time; the
// CPU layer computes each bond once over its thread ranges and fuses and
// folds the steps. A new backend (MPI, GPU) joins the list in backends().
#include <catch2/catch.hpp>

#include <omp.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "core/backend/backend.hpp"
#include "core/integrate/explosion_guard.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/system/system.hpp"
#include "scenes.hpp"

using namespace gp;
using namespace gp::test;

namespace {

std::vector<const Backend*> backends() { return {&reference_backend(), &cpu_backend()}; }

// A bonded gas compacted at 2e-3 per tau, above parallel_min_particles and
// sorted as jobs sort it: contacts form and the list is rebuilt, bonds
// yield. With shear the box tilts (the CPU layer fuses no step there).
System compacted_gas() { return bonded_gas(6000, 17.5, 71); }

struct Outcome {
  System s;
  Integrator integ;
  ForceTally last;    // the tally of the last step
  ForceTally forces;  // a tallied force call after the run
};

// 200 steps in stretches as jobs run them between rows (the guard judging
// every step), then one tallied force call.
Outcome run_on(const Backend& b, bool shear, Integrator::FoldStarts fold) {
  Outcome o{compacted_gas(), Integrator{}, {}, {}};
  o.integ.backend = &b;
  o.integ.fold_starts = fold;
  o.integ.deformation.reference = o.s.box;
  o.integ.deformation.compaction = StrainSchedule::constant(2e-3);
  if (shear) o.integ.deformation.shear_rate_xy = 2e-3;
  const ExplosionGuard guard(o.s);
  o.integ.run(o.s, 80, &guard);
  o.integ.run(o.s, 1, &guard);
  o.last = o.integ.run(o.s, 119, &guard);
  o.forces = b.forces(o.s, true);
  return o;
}

void require_same_tally(const ForceTally& a, const ForceTally& b) {
  for (int c = 0; c < 6; ++c) REQUIRE(a.virial.v[c] == b.virial.v[c]);
  REQUIRE(a.e_bond == b.e_bond);
  REQUIRE(a.e_contact == b.e_contact);
  REQUIRE(a.e_wall == b.e_wall);
  REQUIRE(a.contact_entries == b.contact_entries);
  REQUIRE(a.yield_entries == b.yield_entries);
}

}  // namespace

TEST_CASE("Every backend gives the reference's bits - a compacted bonded gas with contacts and plasticity",
          "[integrate][threads][backend]") {
  const int threads = GENERATE(1, 2);
  const bool shear = GENERATE(false, true);
  const auto fold = GENERATE(Integrator::FoldStarts::never, Integrator::FoldStarts::always);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  const Outcome ref = run_on(reference_backend(), shear, fold);
  std::uint64_t cpu_fused = 0;
  for (const Backend* b : backends()) {
    INFO("backend " << b->name() << ", threads " << threads << ", shear " << shear << ", fold "
                    << (fold == Integrator::FoldStarts::always));
    const Outcome o = run_on(*b, shear, fold);
    REQUIRE(o.s.particles.x == ref.s.particles.x);
    REQUIRE(o.s.particles.v == ref.s.particles.v);
    REQUIRE(o.s.particles.f == ref.s.particles.f);
    REQUIRE(o.s.bonds.e_p == ref.s.bonds.e_p);
    REQUIRE(o.s.bonds.activated == ref.s.bonds.activated);
    REQUIRE(std::memcmp(&o.s.box, &ref.s.box, sizeof(Box)) == 0);
    REQUIRE(o.s.step == ref.s.step);
    REQUIRE(o.s.time == ref.s.time);
    REQUIRE(o.s.contacts.builds == ref.s.contacts.builds);
    require_same_tally(o.last, ref.last);
    require_same_tally(o.forces, ref.forces);
    REQUIRE_NOTHROW(o.s.check());
    if (b == &cpu_backend()) cpu_fused = o.integ.fused_steps;
  }
  omp_set_num_threads(saved);
  // not vacuous: the list was rebuilt, bonds yielded, and the CPU layer fused
  // its steps where the box does not tilt while the reference fused none
  REQUIRE(ref.s.contacts.builds > 1);
  REQUIRE(ref.s.bonds.count_activated() > 0);
  REQUIRE(ref.integ.fused_steps == 0u);
  REQUIRE(cpu_fused == (shear ? 0u : 200u - 3u));
}

TEST_CASE("An integrator without a backend asks the CPU layer's", "[integrate][backend]") {
  System a = compacted_gas(), b = a;
  Integrator by_default, by_cpu;
  by_cpu.backend = &cpu_backend();
  by_default.run(a, 20);
  by_cpu.run(b, 20);
  REQUIRE(a.particles.x == b.particles.x);
  REQUIRE(by_default.fused_steps == by_cpu.fused_steps);
  REQUIRE(by_default.fused_steps == 19u);
}
