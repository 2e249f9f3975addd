// The contact list equals a brute-force search on random periodic
// configurations, orthogonal and tilted, flat and strongly compressed, and
// no pair comes within d unlisted before the list says it must be rebuilt.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstring>
#include <set>
#include <tuple>

#include "core/integrate/velocity_verlet.hpp"
#include "core/measure/thermo.hpp"
#include "core/neighbor/contact_list.hpp"
#include "scenes.hpp"

using namespace gp;
using namespace gp::test;

namespace {

using Key = std::tuple<std::uint32_t, std::uint32_t, int, int, int>;

// Every (i, j, image) with |x_j + h image - x_i| < reach, all images that
// can reach, excluding bonded pairs and a particle with itself unshifted.
std::set<Key> brute_force(const System& s, double reach) {
  std::set<Key> out;
  const auto w = s.box.perpendicular_widths();
  int R[3];
  for (int k = 0; k < 3; ++k) R[k] = int(std::ceil(reach / w[k])) + 1;
  for (std::uint32_t i = 0; i < s.size(); ++i)
    for (std::uint32_t j = 0; j < s.size(); ++j) {
      if (!s.bonds.empty() && s.bonds.bonded(i, j)) continue;
      for (int ix = -R[0]; ix <= R[0]; ++ix)
        for (int iy = -R[1]; iy <= R[1]; ++iy)
          for (int iz = -R[2]; iz <= R[2]; ++iz) {
            if (i == j && ix == 0 && iy == 0 && iz == 0) continue;
            const Vec3 d = s.particles.x[j] + s.box.h_times({double(ix), double(iy), double(iz)}) - s.particles.x[i];
            if (norm2(d) < reach * reach) out.insert({i, j, ix, iy, iz});
          }
    }
  return out;
}

std::set<Key> listed(const ContactList& c) {
  std::set<Key> out;
  for (std::uint32_t i = 0; i + 1 < c.offset.size(); ++i)
    for (std::uint32_t k = c.offset[i]; k < c.offset[i + 1]; ++k) {
      const ContactEntry& e = c.entries[k];
      out.insert({i, e.j, e.ix, e.iy, e.iz});
    }
  return out;
}

void check_against_brute_force(System& s) {
  s.contacts.build(s.particles, &s.bonds, s.box);
  const std::set<Key> expect = brute_force(s, s.contacts.cutoff + s.contacts.skin);
  const std::set<Key> got = listed(s.contacts);
  REQUIRE(got.size() == s.contacts.entries.size());  // no duplicates
  REQUIRE(got == expect);
}

Box tilted(double side) {
  Box b = Box::cube(side);
  b.xy = 0.45 * side;
  b.xz = -0.3 * side;
  b.yz = 0.2 * side;
  return b;
}

}  // namespace

TEST_CASE("The contact list equals brute force in an orthogonal box", "[neighbor]") {
  System s = random_gas(400, Box::cube(7.0), 71);
  bond_all_within(s, 0.8);  // some pairs bonded: they must be excluded
  check_against_brute_force(s);
}

TEST_CASE("The contact list equals brute force in a tilted box", "[neighbor]") {
  System s = random_gas(400, tilted(7.0), 72);
  bond_all_within(s, 0.8);
  check_against_brute_force(s);
}

TEST_CASE("The contact list equals brute force in flat boxes thinner than the contact range", "[neighbor]") {
  // widths below d + skin: particles see several images of each other and of themselves
  for (Box b : {Box{{0, 0, 0}, 9.0, 9.0, 0.9}, Box{{1, -2, 3}, 0.7, 8.0, 1.1}}) {
    System s = random_gas(120, b, 73);
    check_against_brute_force(s);
  }
  Box b{{0, 0, 0}, 8.0, 6.0, 0.8};
  b.xy = 3.5;
  b.xz = 0.3;
  b.yz = -0.35;
  System s = random_gas(100, b, 74);
  check_against_brute_force(s);
}

TEST_CASE("The contact list stays exact through a large compaction - and is rebuilt in time", "[neighbor]") {
  for (bool tilt : {false, true}) {
    System s = random_gas(300, tilt ? tilted(9.5) : Box::cube(9.5), 75);
    random_velocities(s, 0.5, 76);
    s.effects.contacts = true;  // the dynamics move particles; the list must follow
    Integrator integ;
    integ.deformation.reference = s.box;
    integ.deformation.compaction = StrainSchedule::constant(2e-2);  // volume to ~e^-3.6 in 600 steps
    integ.setup(s);
    for (int k = 0; k < 600; ++k) {
      integ.step(s, false);
      if (k % 50 == 0 || k == 599) {
        // completeness between rebuilds: every pair closer than d is listed
        const std::set<Key> close = brute_force(s, s.model.d);
        const std::set<Key> got = listed(s.contacts);
        for (const Key& key : close) REQUIRE(got.count(key) == 1);
      }
    }
    REQUIRE(s.contacts.builds > 3);
    check_against_brute_force(s);
  }
}

TEST_CASE("The drift bound spares the rebuild check and rebuilds at the steps checking every step would",
          "[neighbor]") {
  // Integrator::drift_bound grows by dt max|v| per step; the pass over all
  // positions runs only when the bound could meet the criterion. Against an
  // integrator whose bound is forgotten before every step (so it checks
  // every step): the same rebuild steps and the same bits, with fewer checks.
  for (bool tilt : {false, true}) {
    System s = random_gas(300, tilt ? tilted(9.5) : Box::cube(9.5), 79);
    random_velocities(s, 0.05, 80);
    s.effects.contacts = true;
    s.effects.damping = true;
    Integrator bounded;
    bounded.deformation.reference = s.box;
    bounded.deformation.compaction = StrainSchedule::constant(5e-3);
    if (tilt) bounded.deformation.shear_rate_xy = 5e-3;  // the triclinic stretch bound
    Integrator every = bounded;
    System t = s;
    bounded.setup(s);
    every.setup(t);
    std::vector<std::uint64_t> builds_s, builds_t;
    for (int k = 0; k < 1500; ++k) {
      bounded.step(s, false);
      every.drift_bound = {};
      every.step(t, false);
      builds_s.push_back(s.contacts.builds);
      builds_t.push_back(t.contacts.builds);
    }
    REQUIRE(s.contacts.builds >= 3);  // the criterion fired, and the bound let it
    CHECK(builds_s == builds_t);
    CHECK(every.exact_checks == 1500);
    CHECK(bounded.exact_checks < 1500 / 2);
    CHECK(std::memcmp(s.particles.x.data(), t.particles.x.data(), s.size() * sizeof(Vec3)) == 0);
    CHECK(std::memcmp(s.particles.v.data(), t.particles.v.data(), s.size() * sizeof(Vec3)) == 0);
    const std::set<Key> close = brute_force(s, s.model.d);
    const std::set<Key> got = listed(s.contacts);
    for (const Key& key : close) REQUIRE(got.count(key) == 1);
  }
}

TEST_CASE("Shear beyond half a box flips the tilt back and the contact list stays exact", "[neighbor][shear]") {
  System s = random_gas(300, Box::cube(8.0), 77);
  random_velocities(s, 0.2, 78);
  s.effects.contacts = true;
  s.effects.damping = true;
  Integrator integ;
  integ.deformation.reference = s.box;
  integ.deformation.shear_rate_xy = 2e-2;  // gamma = 1.6 after 800 steps: the tilt passes lx/2 three times
  integ.setup(s);
  int flips_seen = 0;
  double last_xy = s.box.xy;
  for (int k = 0; k < 800; ++k) {
    integ.step(s, false);
    // LAMMPS's convention: the tilt stays within half an edge (plus round-off)
    REQUIRE(std::abs(s.box.xy) <= 0.5 * s.box.lx * (1 + 1e-9));
    if (s.box.xy < last_xy) ++flips_seen;
    last_xy = s.box.xy;
    if (k % 40 == 0 || k == 799) {
      const std::set<Key> close = brute_force(s, s.model.d);
      const std::set<Key> got = listed(s.contacts);
      for (const Key& key : close) REQUIRE(got.count(key) == 1);
    }
  }
  REQUIRE(flips_seen >= 2);
  check_against_brute_force(s);
}

TEST_CASE("Bonds see the right image through tilt flips", "[neighbor][shear]") {
  // A bonded lattice sheared to gamma = 1.6 affinely: the longest bond, along
  // y, stretches to sqrt(1 + gamma^2) = 1.89 of its length (strain 0.89); a
  // bond seen through a wrong image would be box-sized (strain ~ 7).
  System s = cubic_lattice(8, 1.0);
  bond_all_within(s, 1.2);
  s.effects.bonds = true;
  Integrator integ;
  integ.deformation.reference = s.box;
  integ.deformation.shear_rate_xy = 2e-2;
  for (int k = 0; k < 800; ++k) integ.step(s, false);
  REQUIRE(std::abs(s.box.xy) <= 0.5 * s.box.lx * (1 + 1e-9));
  const double gamma = 2e-2 * s.time;
  REQUIRE(gamma == Approx(1.6));
  // with no forces beyond bonds, the lattice follows the remap, up to the
  // bonds' own response, which is bounded by the affine strain
  REQUIRE(max_bond_strain(s) < std::sqrt(1 + gamma * gamma) - 1 + 0.05);
  REQUIRE(max_bond_strain(s) > 0.1);
}
