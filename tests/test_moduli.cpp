// Moduli of a confined packing: the fitted K_P and G_P of an FCC lattice with
// nearest-neighbour springs equal its elastic constants from the bond sum,
// the measurement leaves the state alone, the least-squares fit and the
// error propagation of nu_P are right, and the amorphous bulk solid has the
// paper's K = 1.24 k/d.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>

#include "core/build/bulk_solid.hpp"
#include "core/measure/moduli.hpp"
#include "core/system/system.hpp"

using namespace gp;

namespace {

// Perfect FCC lattice of n^3 cubic cells (edge c = sqrt(2) a), every
// nearest-neighbour pair (distance a) bonded with r0 = a: stress-free.
System fcc_nn(int n, double a) {
  const double c = a * std::sqrt(2.0);
  System s;
  s.box = Box::cube(n * c);
  const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  std::int64_t id = 1;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        for (const Vec3& b : basis)
          s.particles.add(id++, {(x + b.x + 0.25) * c, (y + b.y + 0.25) * c, (z + b.z + 0.25) * c});
  std::vector<BondPair> pairs;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      const double r = norm(s.box.minimum_image(s.particles.x[j] - s.particles.x[i]));
      if (r < 1.2 * a) pairs.push_back({std::uint32_t(i), std::uint32_t(j), r});
    }
  s.bonds = Bonds::from_pairs(s.size(), pairs);
  s.effects = Effects::paper();
  return s;
}

}  // namespace

TEST_CASE("K_P and G_P of an FCC lattice with nearest-neighbour springs are its elastic constants", "[moduli]") {
  // Bond sum, valid because every FCC site is a centre of inversion (no
  // internal relaxation) and the lattice is stress-free:
  //   C_ijkl = (1/V) sum_bonds k r0^2 n_i n_j n_k n_l,
  // with 6 bonds of length a per particle, directions (+-1, +-1, 0)/sqrt 2 and
  // permutations, and V = a^3/sqrt 2 per particle:
  //   C11 = sqrt2 k/a, C12 = C44 = k/(sqrt2 a)  (Cauchy relation),
  //   K = (C11 + 2 C12)/3 = 2 sqrt2/3 k/a,  G_xy = C44,  nu_P = 1/5.
  const auto [k, a] = GENERATE(std::make_pair(1.0, 1.0), std::make_pair(2.5, 1.1));
  System s = fcc_nn(3, a);
  s.model.k = k;
  REQUIRE(s.bonds.count() == 6 * s.size());
  const System before = s;
  ModuliOptions o;
  o.steps = 60;  // the lattice follows affinely at any rate (no force on any particle)
  o.samples = 30;
  const ModuliResult m = measure_moduli(s, o);
  const double K = 2 * std::sqrt(2.0) / 3 * k / a, G = k / (std::sqrt(2.0) * a);
  std::printf("FCC k=%g a=%g: K_P = %.8f +- %.1e (bond sum %.8f), G_P = %.8f +- %.1e (C44 %.8f), nu_P = %.6f\n", k, a,
              m.K_P, m.K_P_err, K, m.G_P, m.G_P_err, G, m.nu_P);
  // The pressure of harmonic springs under per-edge strain eps (volumetric
  // x = 3 eps) is P = 2 sqrt2 k/a (1 - e^-eps) e^2eps = K x (1 + x/2 + O(x^2)),
  // so a line fitted over 0..X, X = 6e-4, has a slope K (1 + X/2): 3e-4 above
  // K. Cubic terms add ~X^2 = 4e-7; the uneven sample spacing (the first
  // sample at 0, the others one step behind their nominal strain) shifts the
  // slope by O(X / samples) = 2e-5. Hence 5e-5 about K (1 + X/2).
  const double X = o.bulk_strain;
  CHECK(std::abs(m.K_P / (K * (1 + X / 2)) - 1) < 5e-5);
  // The shear stress is odd in gamma: corrections O(gamma^2) = 1.6e-7.
  CHECK(m.G_P == Approx(G).epsilon(1e-6));
  CHECK(m.nu_P == Approx(0.2).epsilon(1e-3));  // inherits K's 3e-4
  // the fit errors measure the curvature only: far below the tolerance
  CHECK(m.K_P_err < 1e-4 * K);
  CHECK(m.G_P_err < 1e-6 * G);
  CHECK(std::abs(m.P0) < 1e-12);  // stress-free
  CHECK(m.yielded_bonds == 0);
  // the state was copied, never modified
  CHECK(s.box.lx == before.box.lx);
  CHECK(s.box.xy == before.box.xy);
  CHECK(s.step == before.step);
  for (std::size_t i = 0; i < s.size(); ++i) CHECK(s.particles.x[i] == before.particles.x[i]);
}

TEST_CASE("The least-squares slope and its standard error match closed forms", "[moduli]") {
  // exact line: slope 2, no residual
  const double x[] = {0, 1, 2, 3, 4};
  const double y[] = {1, 3, 5, 7, 9};
  LinearFit f = least_squares(x, y, 5);
  CHECK(f.slope == 2.0);
  CHECK(f.intercept == 1.0);
  CHECK(f.slope_err == 0.0);
  // residuals +-1 alternating about y = x on x = 0..3: slope = 1 + S_xy(r)/S_xx
  // with S_xx = 5 and S_xy(r) = sum (x - 1.5) r = (-1.5)(1) + (-0.5)(-1) + (0.5)(1) + (1.5)(-1) = -2
  const double x2[] = {0, 1, 2, 3};
  const double y2[] = {1, 0, 3, 2};
  f = least_squares(x2, y2, 4);
  CHECK(f.slope == Approx(1.0 - 2.0 / 5.0));
  // residual sum of squares from the fitted line, then sqrt(SS/(n-2)/S_xx)
  double ss = 0;
  for (int i = 0; i < 4; ++i) ss += std::pow(y2[i] - (f.intercept + f.slope * x2[i]), 2);
  CHECK(f.slope_err == Approx(std::sqrt(ss / 2 / 5.0)));
  CHECK_THROWS(least_squares(x, y, 1));
}

TEST_CASE("The error of nu_P is propagated from K_P and G_P", "[moduli]") {
  const double K = 1.3, G = 0.7, dK = 0.01, dG = 0.02;
  const double h = 1e-6;  // central differences, error O(h^2)
  const double dnu_dK = (poisson_ratio(K + h, G) - poisson_ratio(K - h, G)) / (2 * h);
  const double dnu_dG = (poisson_ratio(K, G + h) - poisson_ratio(K, G - h)) / (2 * h);
  CHECK(poisson_ratio_err(K, dK, G, dG) == Approx(std::hypot(dnu_dK * dK, dnu_dG * dG)).epsilon(1e-8));
  CHECK(poisson_ratio(1.0, 0.6) == Approx(0.25));  // nu = 1/4 <=> G = 3K/5
}

TEST_CASE("The elastic bulk solid has the paper's bulk modulus K = 1.24 k/d and nu near 1/4", "[moduli][long]") {
  BuildReport rep;
  System s = bulk_solid(20.0, 1, &rep);
  s.model.eps_p = 1.0;  // elastic
  ModuliOptions o;
  o.rate = 1e-5;
  o.samples = 40;
  const ModuliResult m = measure_moduli(s, o);
  std::printf(
      "bulk solid L=20 (%zu particles, %.2f bonds/particle): K_P = %.4f +- %.4f k/d (paper 1.24), "
      "G_P = %.4f +- %.4f, nu_P = %.4f +- %.4f (paper 1/4), %lld + %lld steps\n",
      rep.particles, rep.bonds_per_particle, m.K_P, m.K_P_err, m.G_P, m.G_P_err, m.nu_P, m.nu_P_err,
      static_cast<long long>(m.steps_bulk), static_cast<long long>(m.steps_shear));
  // the paper's calibrated value, within the 10% the issue allows (different
  // packing protocol, finite size and rate)
  CHECK(m.K_P == Approx(1.24).epsilon(0.10));
  // "close to 1/4": the value the paper assumes for E_eff; 0.05 is 20%
  CHECK(m.nu_P == Approx(0.25).margin(0.05));
}
