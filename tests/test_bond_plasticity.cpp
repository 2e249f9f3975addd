// A bond yields at eps_p and caps its force: the hysteresis loop of the
// paper's Fig. 1, point by point against its closed form.
#include <catch2/catch.hpp>

#include <cmath>
#include <functional>

#include "core/backend/backend.hpp"
#include "core/system/system.hpp"

using namespace gp;

namespace {

// Two particles along x, bonded with r0 = 1, in a box much larger than the bond.
System two_particles(double r0) {
  System s;
  s.box = Box::cube(20.0);
  s.particles.add(1, {10.0, 10.0, 10.0});
  s.particles.add(2, {10.0 + r0, 10.0, 10.0});
  s.bonds = Bonds::from_pairs(2, {{0, 1, r0}});
  s.effects.bonds = true;
  s.effects.plasticity = true;
  return s;
}

// Bond force on particle 1 along +x, attractive positive, units k r0.
double bond_force(System& s, double r) {
  s.particles.x[1].x = s.particles.x[0].x + r;
  compute_forces(s, false);
  return s.particles.f[0].x;
}

struct Leg {
  double from, to;                       // strain e = (r - r0)/r0 at the ends
  std::function<double(double)> closed;  // force / (k r0) along the leg
};

}  // namespace

TEST_CASE("A bond yields at eps_p and caps its force: Fig. 1 loop - cap relative to r0 (LAMMPS)", "[plasticity]") {
  const double eps_p = 0.1, r0 = 1.0;
  System s = two_particles(r0);
  s.model.eps_p = eps_p;
  s.model.cap = PlasticCap::r0;
  // Compression to -0.2, extension to +0.2, compression to -0.15 (Fig. 1's legs).
  // Closed form: the force is k r0 (e - e_p) with e_p moving only when the cap
  // is reached; on each leg that is min/max of the elastic line and the cap.
  const Leg legs[] = {
      {0.0, -0.2, [&](double e) { return std::max(e, -eps_p); }},
      {-0.2, 0.2, [&](double e) { return std::min(e - (-0.2 + eps_p), eps_p); }},
      {0.2, -0.15, [&](double e) { return std::max(e - (0.2 - eps_p), -eps_p); }},
  };
  const int points = 400;
  for (const Leg& leg : legs)
    for (int q = 0; q <= points; ++q) {
      const double e = leg.from + (leg.to - leg.from) * q / points;
      const double F = bond_force(s, r0 * (1.0 + e));
      // round-off: e and r carry ~1e-16 relative error, so the force ~1e-15
      REQUIRE(F == Approx(leg.closed(e)).margin(1e-12));
    }
  // The cap was hit both ways: the bond is plastically activated, e_p = e_last + eps_p.
  CHECK(s.bonds.count_activated() == 1);
  CHECK(s.bonds.e_p[0] == Approx(-0.15 + eps_p).margin(1e-14));
  CHECK(s.bonds.e_p[0] == s.bonds.e_p[1]);  // both copies of the bond agree to the bit
}

TEST_CASE("With the cap relative to r_eq (the paper's wording) - |(r - r_eq)/r_eq| never exceeds eps_p",
          "[plasticity]") {
  const double eps_p = 0.1, r0 = 1.0;
  System s = two_particles(r0);
  s.model.eps_p = eps_p;
  s.model.cap = PlasticCap::r_eq;
  for (double e : {-0.05, -0.1, -0.15, -0.2, -0.1, 0.0, 0.1, 0.2, 0.1, 0.0}) {
    const double r = r0 * (1.0 + e);
    const double F = bond_force(s, r);
    const double r_eq = (1.0 + s.bonds.e_p[0]) * r0;
    // round-off of e_p = r/((1 +- eps_p) r0) - 1: a few ulps
    REQUIRE(std::abs((r - r_eq) / r_eq) <= eps_p * (1 + 1e-14));
    REQUIRE(F == Approx(r - r_eq).margin(1e-14));  // k = 1
  }
  // Closed form in compression from rest: elastic while e >= -eps_p; once
  // capped, r_eq = r/(1 - eps_p), so F = -k r eps_p/(1 - eps_p).
  System c = two_particles(r0);
  c.model.eps_p = eps_p;
  c.model.cap = PlasticCap::r_eq;
  for (int q = 0; q <= 300; ++q) {
    const double e = -0.001 * q;
    const double r = r0 * (1.0 + e);
    const double expect = e >= -eps_p ? r - r0 : -r * eps_p / (1.0 - eps_p);
    REQUIRE(bond_force(c, r) == Approx(expect).margin(1e-12));
  }
}

TEST_CASE("Below eps_p a plastic bond computes the elastic force to the bit", "[plasticity]") {
  System a = two_particles(1.0), b = two_particles(1.0);
  a.model.eps_p = 0.5;
  b.effects.plasticity = false;
  for (double r : {0.7, 0.93, 1.0, 1.01, 1.3}) {
    REQUIRE(bond_force(a, r) == bond_force(b, r));
  }
  CHECK(a.bonds.count_activated() == 0);
  CHECK(a.bonds.e_p[0] == 0.0);
}

TEST_CASE("eps_p at the edges: 1e-4 yields at once without division trouble - 10 never yields", "[plasticity]") {
  System tiny = two_particles(1.0), huge = two_particles(1.0);
  tiny.model.eps_p = 1e-4;
  huge.model.eps_p = 10.0;
  for (double e : {-0.3, 0.2, -0.01, 0.5}) {
    const double Ft = bond_force(tiny, 1.0 + e);
    REQUIRE(std::isfinite(Ft));
    REQUIRE(std::abs(Ft) == Approx(1e-4).margin(1e-15));  // capped at k r0 eps_p
    REQUIRE(bond_force(huge, 1.0 + e) == Approx(e).margin(1e-15));
  }
  CHECK(huge.bonds.count_activated() == 0);
}
