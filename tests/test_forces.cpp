// Forces are minus the gradient of the energy, pairs obey Newton's third
// law, and the virial pressure of a uniformly strained lattice is the
// closed form.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/backend/backend.hpp"
#include "core/integrate/deformation.hpp"
#include "core/measure/thermo.hpp"
#include "core/neighbor/contact_list.hpp"
#include "scenes.hpp"

using namespace gp;
using namespace gp::test;

namespace {

double potential_energy(System& s) {
  s.contacts.build(s.particles, &s.bonds, s.box, false);
  const ForceTally t = compute_forces(s, true);
  return t.e_bond + t.e_contact + t.e_wall;
}

// Compares every force component with a central difference of the energy.
void check_gradient(System& s) {
  s.contacts.cutoff = s.model.d;
  potential_energy(s);
  const std::vector<Vec3> f = s.particles.f;
  // h = 1e-6 d: truncation error O(h^2 F''') ~ 1e-12 and round-off
  // ~ eps E / h ~ 1e-16 * 100 / 1e-6 = 1e-8; so 1e-6 is a safe bound on
  // forces of order 0.01 to 1.
  const double h = 1e-6;
  for (std::size_t i = 0; i < s.size(); i += 7)
    for (int a = 0; a < 3; ++a) {
      const double x0 = s.particles.x[i][a];
      s.particles.x[i][a] = x0 + h;
      const double ep = potential_energy(s);
      s.particles.x[i][a] = x0 - h;
      const double em = potential_energy(s);
      s.particles.x[i][a] = x0;
      REQUIRE(f[i][a] == Approx(-(ep - em) / (2 * h)).margin(1e-6));
    }
}

}  // namespace

TEST_CASE("Bond forces are minus the gradient of the bond energy - also with r_eq != r0", "[forces]") {
  System s = cubic_lattice(5, 1.0);
  jiggle(s, 0.3, 11);
  bond_all_within(s, 1.5);
  // give bonds a plastic strain so that r_eq != r0, then stop them yielding
  for (std::size_t k = 0; k < s.bonds.e_p.size(); ++k) s.bonds.e_p[k] = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t k = s.bonds.row_begin(i); k < s.bonds.row_end(i); ++k)
      s.bonds.e_p[k] = 0.01 * double((i * 7 + s.bonds.partner[k] * 7) % 5);  // same on both copies
  jiggle(s, 0.1, 12);
  s.effects.bonds = true;
  s.effects.plasticity = true;
  s.model.eps_p = 10.0;  // never yields: the energy is a function of positions
  check_gradient(s);
}

TEST_CASE("Contact forces with the cubic term are minus the gradient of the contact energy", "[forces]") {
  System s = random_gas(150, Box::cube(5.0), 3);  // dense: many overlaps, some deep
  s.effects.contacts = true;
  s.effects.contact_cubic = true;
  check_gradient(s);
  s.effects.contact_cubic = false;
  check_gradient(s);
}

TEST_CASE("Contacts in a tilted box are minus the gradient too", "[forces]") {
  Box b = Box::cube(5.0);
  b.xy = 1.7;
  b.xz = -1.1;
  b.yz = 2.2;
  System s = random_gas(150, b, 5);
  s.effects.contacts = true;
  s.effects.contact_cubic = true;
  check_gradient(s);
}

TEST_CASE("The spherical wall's force is minus the gradient of its energy", "[forces]") {
  System s = random_gas(200, Box::cube(12.0), 8);
  s.effects.wall = true;
  s.model.wall_centre = {6, 6, 6};
  s.model.wall_radius = 4.0;
  s.model.k_wall = 3.0;
  check_gradient(s);
}

TEST_CASE("Pair forces obey Newton's third law: the total force vanishes to round-off", "[forces]") {
  System s = cubic_lattice(6, 1.0);
  jiggle(s, 0.4, 21);
  bond_all_within(s, 1.3);
  random_velocities(s, 0.5, 22);
  s.effects = Effects::paper();
  s.model.eps_p = 0.02;
  s.contacts.build(s.particles, &s.bonds, s.box);
  compute_forces(s, false);
  Vec3 sum{}, abs_sum{};
  for (const Vec3& f : s.particles.f) {
    sum += f;
    abs_sum += Vec3{std::abs(f.x), std::abs(f.y), std::abs(f.z)};
  }
  // each pair force enters twice with opposite sign, bit for bit; what
  // remains is the rounding of the sum, below eps * sum |f|
  for (int a = 0; a < 3; ++a) REQUIRE(std::abs(sum[a]) <= 1e-14 * abs_sum[a]);
}

TEST_CASE("The virial pressure of a uniformly strained bonded lattice equals its closed form", "[forces]") {
  // Simple cubic, spacing a = 1, bonds to the 6 nearest (r0 = 1) and 12
  // next-nearest (r0 = sqrt 2) neighbours: per particle sum r0^2 = 3 + 12 = 15
  // over its 9 bonds. Under a uniform stretch 1 + e every bond carries
  // F = k e r0 (attractive), so P = -(1/3V) sum_bonds F r = -5 k e / (1 + e)^2.
  for (double e : {-0.02, -0.005, 0.003, 0.01}) {
    System s = cubic_lattice(6, 1.0);
    bond_all_within(s, 1.5);
    s.effects.bonds = true;
    s.effects.contacts = true;  // every pair within 1.5 is bonded: no contact may appear
    const double f = 1.0 + e;
    s.box.lx *= f;
    s.box.ly *= f;
    s.box.lz *= f;
    for (Vec3& x : s.particles.x) x *= f;
    s.contacts.build(s.particles, &s.bonds, s.box);
    const Thermo th = measure_thermo(s, compute_forces(s, true));
    const double closed = -5.0 * e / (f * f);
    REQUIRE(th.pressure == Approx(closed).epsilon(1e-12));  // round-off of ~1e4 terms
    REQUIRE(th.stress.v[3] == Approx(0.0).margin(1e-14));
    REQUIRE(th.contacts == 0);
    // energy: per particle 9 bonds, (1/2) k (e r0)^2 each: (1/2) e^2 (3 + 12) per particle
    REQUIRE(th.e_bond == Approx(0.5 * e * e * 15.0 * s.size()).epsilon(1e-12));
  }
}

TEST_CASE("A sheared bonded lattice has the closed-form shear stress", "[forces]") {
  // Simple shear gamma of the same lattice (x += gamma y): for central
  // springs without prestress sigma_xy = C44 gamma with
  // C44 = (1/V) sum_bonds k r0^2 n_x^2 n_y^2. Per particle (volume a^3 = 1)
  // only its two next-nearest bonds along (1, +-1, 0)/sqrt2 count, each
  // r0^2 n_x^2 n_y^2 = 2 * 1/4: C44 = k/a. Corrections are O(gamma).
  const double gamma = 1e-5;
  System s = cubic_lattice(6, 1.0);
  bond_all_within(s, 1.5);
  s.effects.bonds = true;
  const double e[6] = {0, 0, 0, gamma, 0, 0};
  apply_strain(s, e);
  const Thermo th = measure_thermo(s, compute_forces(s, true));
  // LAMMPS's pressure tensor is minus the stress: p_xy = -sigma_xy
  REQUIRE(-th.stress.v[3] == Approx(1.0 * gamma).epsilon(1e-4));  // O(gamma) relative correction
}
