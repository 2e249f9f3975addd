// Scene builders (core/build/): the amorphous solid, bonds within 1.5 d, the
// bulk solid, a grain, the jammed packing of grains, and `grainpress build`.
// Checks are closed forms, brute force over all pairs, and DESIGN.md's
// reference numbers (LAMMPS: 15.1 bonds per particle).
#include <omp.h>

#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/build/amorphous_packing.hpp"
#include "core/build/bond_within.hpp"
#include "core/build/bulk_solid.hpp"
#include "core/build/fire.hpp"
#include "core/build/grain.hpp"
#include "core/build/grain_packing.hpp"
#include "core/build/replicate.hpp"
#include "core/build/rng.hpp"
#include "core/build/sphere_packing.hpp"
#include "core/io/lammps_data.hpp"
#include "core/state/parallel.hpp"
#include "core/system/system.hpp"

using namespace gp;

namespace {

// Brute force over all pairs (minimum image): every pair closer than cutoff
// is bonded with r0 its length, and no other pair is. Returns the number of
// pairs found.
std::size_t require_bonded_exactly_within(const System& s, double cutoff) {
  std::size_t found = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      const double r = norm(s.box.minimum_image(s.particles.x[j] - s.particles.x[i]));
      const bool bonded = s.bonds.bonded(i, j);
      if ((r < cutoff) != bonded) {
        INFO("pair " << i << " " << j << " at r = " << r << " bonded " << bonded);
        REQUIRE((r < cutoff) == bonded);
      }
      found += bonded;
    }
  REQUIRE(found == s.bonds.count());
  // r0 is the length at build: round-off of one subtraction and one sqrt
  for (const BondPair& b : s.bonds.pairs())
    REQUIRE(b.r0 == Approx(norm(s.box.minimum_image(s.particles.x[b.j] - s.particles.x[b.i]))).epsilon(1e-14));
  return found;
}

bool same_positions(const System& a, const System& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!(a.particles.x[i] == b.particles.x[i])) return false;
  return true;
}

}  // namespace

TEST_CASE("Random doubles take the 53 high bits of mt19937_64 and are uniform in the unit interval", "[build]") {
  BuildRng a(42), b(42);
  std::mt19937_64 ref(42);
  double sum = 0.0;
  const int n = 100000;
  for (int k = 0; k < n; ++k) {
    const double u = a.uniform();
    REQUIRE(u == double(ref() >> 11) * 0x1.0p-53);
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    sum += u;
  }
  // mean 1/2, standard error sqrt(1/12 / n) = 9.1e-4: 5 sigma
  REQUIRE(std::abs(sum / n - 0.5) < 5 * std::sqrt(1.0 / 12.0 / n));
}

TEST_CASE("Random rotations are proper rotations - uniform on the sphere of directions", "[build]") {
  BuildRng rng(7);
  Vec3 mean{};
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    double q[4];
    rng.quaternion(q);
    const Rotation r = Rotation::from_quaternion(q);
    const Vec3 ex = r({1, 0, 0}), ey = r({0, 1, 0}), ez = r({0, 0, 1});
    // orthonormal and right-handed, to round-off
    REQUIRE(norm(ex) == Approx(1).epsilon(1e-14));
    REQUIRE(dot(ex, ey) == Approx(0).margin(1e-14));
    REQUIRE(norm(cross(ex, ey) - ez) < 1e-14);
    mean += ez;
  }
  // each component of a uniform unit vector has variance 1/3: 5 sigma
  mean *= 1.0 / n;
  for (int c = 0; c < 3; ++c) REQUIRE(std::abs(mean[c]) < 5 * std::sqrt(1.0 / 3.0 / n));
}

TEST_CASE("FIRE whose forces go non-finite says so instead of reporting convergence", "[build]") {
  // A bonded FCC solid in which one bond has a NaN built length, standing in
  // for a minimisation that blew up: every force it touches is NaN. A NaN
  // max |f| must not pass for "below the tolerance".
  System s;
  s.box = Box::cube(3 * std::sqrt(2.0));
  const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  std::int64_t id = 1;
  for (int z = 0; z < 3; ++z)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 3; ++x)
        for (const Vec3& b : basis)
          s.particles.add(id++, std::sqrt(2.0) * Vec3{x + b.x + 0.25, y + b.y + 0.25, z + b.z + 0.25});
  bond_within(s, 1.5);
  s.bonds.r0[0] = std::numeric_limits<double>::quiet_NaN();
  s.bonds.derive_half();  // the half list's copy of r0 too (entry 0 is its bond's upper entry)
  s.effects.bonds = true;
  s.effects.damping = true;
  REQUIRE_THROWS_WITH(fire_minimise(s, FireOptions{}), Catch::Contains("FIRE went non-finite"));
}

TEST_CASE("FIRE finds the equal spacing of three particles on a periodic ring of length 2.7 d", "[build]") {
  // 1-d ring of circumference 2.7 d: equilibrium is spacing 0.9 d, every
  // contact overlapping by 0.1 d; the forces k (d - r) balance only there.
  System s;
  s.box = Box{{0, 0, 0}, 2.7, 6.0, 6.0};
  s.effects.contacts = true;
  s.particles.add(1, {0.1, 3, 3});
  s.particles.add(2, {0.9, 3, 3});
  s.particles.add(3, {2.0, 3, 3});
  FireOptions o;
  o.f_tol = 1e-12;
  const FireResult r = fire_minimise(s, o);
  REQUIRE(r.converged);
  REQUIRE(r.max_force < o.f_tol);
  for (int k = 0; k < 3; ++k) {
    const double gap = norm(s.box.minimum_image(s.particles.x[(k + 1) % 3] - s.particles.x[k]));
    // |f| = k |r_left - r_right| < f_tol, so each spacing is 0.9 within ~f_tol / k
    REQUIRE(gap == Approx(0.9).margin(4 * o.f_tol));
  }
  for (const Vec3& v : s.particles.v) REQUIRE(norm(v) == 0.0);
}

TEST_CASE(
    "The amorphous solid has number density 1.23 / d^3 - is jammed at a small residual pressure - and bonds about 15 "
    "neighbours",
    "[build]") {
  AmorphousOptions o;
  o.side = 8.0;
  o.seed = 11;
  BuildReport r;
  System s = bulk_solid(o, &r);
  const double V = 512.0;
  // N = round(1.23 L^3): the density is exact up to rounding N
  REQUIRE(s.size() == std::size_t(std::llround(1.23 * V)));
  REQUIRE(std::abs(double(s.size()) / V - 1.23) <= 0.5 / V);
  REQUIRE(r.phi == Approx(double(s.size()) * M_PI / 6.0 / V).epsilon(1e-15));
  // Quenched to mechanical equilibrium: forces below FIRE's tolerance and
  // velocities zero. Above jamming the pressure is positive; DESIGN's LAMMPS
  // quench left 6e-3 k/d, so a just-jammed packing stays below 1e-2 k/d.
  REQUIRE(r.max_force < o.fire.f_tol);
  REQUIRE(r.pressure > 0.0);
  REQUIRE(r.pressure < 1e-2);
  for (const Vec3& v : s.particles.v) REQUIRE(norm(v) == 0.0);
  // DESIGN's LAMMPS protocol gave 15.1 bonds per particle; +-10% allows for
  // the sample (630 particles) and the different quench.
  REQUIRE(r.bonds_per_particle == Approx(15.1).margin(1.5));
  REQUIRE(r.bonds_per_particle == Approx(2.0 * double(s.bonds.count()) / double(s.size())).epsilon(1e-15));
  // the bulk solid is the paper's model, one body with no grain
  REQUIRE(s.effects == Effects::paper());
  for (std::int32_t g : s.particles.grain) REQUIRE(g == 0);
  std::printf("amorphous solid L = 8: N = %zu, phi = %.4f, residual pressure %.3e k/d, %.3f bonds per particle\n",
              s.size(), r.phi, r.pressure, r.bonds_per_particle);
}

TEST_CASE("bond_within bonds every pair closer than 1.5 d and no other - through periodic images", "[build]") {
  System s = bulk_solid(6.0, 5);
  REQUIRE(require_bonded_exactly_within(s, 1.5) > 0);
  // a box narrower than two cutoffs is refused
  System narrow;
  narrow.box = Box::cube(2.9);
  narrow.particles.add(1, {0.5, 0.5, 0.5});
  narrow.particles.add(2, {1.5, 0.5, 0.5});
  REQUIRE_THROWS_AS(bond_within(narrow, 1.5), std::invalid_argument);
}

TEST_CASE("The same seed gives the same amorphous packing bit for bit - for any thread count - another seed differs",
          "[build]") {
  // Side 16 d: 5,038 particles, above parallel_min_particles, so the
  // quench's force calls and passes really run on two threads. A looser FIRE
  // tolerance than the default only shortens the quench: the claim is about
  // its bits, not its end point.
  AmorphousOptions o;
  o.side = 16.0;
  o.seed = 3;
  o.fire.f_tol = 1e-2;
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const System a = amorphous_packing(o);
  REQUIRE(a.size() >= gp::parallel_min_particles);
  omp_set_num_threads(2);
  const System b = amorphous_packing(o);
  omp_set_num_threads(threads);
  REQUIRE(same_positions(a, b));
  o.seed = 4;
  const System c = amorphous_packing(o);
  REQUIRE(c.size() == a.size());
  REQUIRE_FALSE(same_positions(a, c));
}

TEST_CASE("The damped quench with viscous drag also ends at rest - jammed at a small pressure", "[build]") {
  AmorphousOptions o;
  o.side = 5.0;
  o.seed = 2;
  o.method = QuenchMethod::damped;
  BuildReport r;
  System s = amorphous_packing(o, &r);
  REQUIRE(s.size() == std::size_t(std::llround(1.23 * 125.0)));
  for (const Vec3& v : s.particles.v) REQUIRE(norm(v) == 0.0);
  REQUIRE(r.pressure > 0.0);
  REQUIRE(r.pressure < 1e-2);  // as for FIRE (DESIGN: 6e-3 k/d from LAMMPS)
  // KE/N < 1e-12 k d^2 leaves velocities ~1e-6 d/tau; with drag 0.5 m/tau and
  // frequencies ~1/tau the forces left are of that order: 1e-4 is a loose bound
  REQUIRE(r.max_force < 1e-4);
  // the same seed, the same bits
  REQUIRE(same_positions(s, amorphous_packing(o)));
}

TEST_CASE(
    "A grain of radius 4 d has 1.23 (4/3) pi R^3 particles - stays inside the smoothing wall - and bonds every pair "
    "within 1.5 d",
    "[build]") {
  const double R = 4.0;
  BuildReport r;
  System g = grain(R, 1, &r);
  const double expected = 1.23 * 4.0 / 3.0 * M_PI * R * R * R;  // 329.7
  REQUIRE(std::abs(double(g.size()) - expected) < 0.05 * expected);
  REQUIRE(r.particles == g.size());
  // The wall (radius R + d/2) pushes centres back inside R with stiffness
  // k_wall = k; a particle pressed outward by its contacts sits F/k_wall
  // beyond, and the residual contact forces of the quench (pressure ~3e-3
  // k/d) are far below 0.15 k d: no centre lies beyond R + 0.15 d (inside
  // the R + d/2); and the cut at R reaches the surface: at density
  // 1.23 the outermost of ~330 centres lies within 0.1 d of R.
  double r_max = 0.0;
  for (const Vec3& x : grain_offsets(g)) r_max = std::max(r_max, norm(x));
  REQUIRE(r_max < R + 0.15);
  REQUIRE(r_max > R - 0.1);
  require_bonded_exactly_within(g, 1.5);
  for (std::int32_t id : g.particles.grain) REQUIRE(id == 1);
  REQUIRE(g.effects == Effects::paper());
  REQUIRE_FALSE(g.effects.wall);
  std::printf("grain R = 4: %zu particles (expected %.1f), r_max %.4f d, %.3f bonds per particle\n", g.size(), expected,
              r_max, r.bonds_per_particle);
}

TEST_CASE("The DEM packing of spheres reaches its target pressure", "[build]") {
  SpherePackingOptions o;
  o.n = 64;
  o.seed = 9;
  o.p_target = 1e-4;
  const SpherePacking p = jammed_sphere_packing(o);
  REQUIRE(p.centres.size() == 64);
  REQUIRE(std::abs(p.pressure / o.p_target - 1.0) <= o.p_rel_tol);
  REQUIRE(p.phi == Approx(64 * M_PI / 6.0 / (p.side * p.side * p.side)).epsilon(1e-12));
  // random jamming of monodisperse spheres: 0.55-0.70 covers small periodic
  // systems (0.64 for large ones; they may also order partly)
  REQUIRE(p.phi > 0.55);
  REQUIRE(p.phi < 0.70);
}

TEST_CASE("A packing of 16 grains of radius 3 d: no two grains closer than d - bonds never cross grains - ids 1..N",
          "[build]") {
  GrainPackingReport r;
  System s = grain_packing(16, 3.0, 1, &r);
  REQUIRE(s.size() == r.particles);
  REQUIRE(s.effects == Effects::paper());
  // ids: global 1..N_total, grains 1..16, each grain contiguous
  for (std::size_t i = 0; i < s.size(); ++i) {
    REQUIRE(s.particles.id[i] == std::int64_t(i + 1));
    REQUIRE(s.particles.grain[i] >= 1);
    REQUIRE(s.particles.grain[i] <= 16);
    if (i) REQUIRE(s.particles.grain[i] >= s.particles.grain[i - 1]);
  }
  // brute force over all pairs: across grains nothing closer than d, and the
  // expansion stopped at first contact (the closest cross pair is at d to
  // the 1e-9 margin the expansion adds, plus round-off)
  double closest = 1e300;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j)
      if (s.particles.grain[i] != s.particles.grain[j])
        closest = std::min(closest, norm(s.box.minimum_image(s.particles.x[j] - s.particles.x[i])));
  REQUIRE(closest >= 1.0);
  REQUIRE(closest < 1.0 + 1e-6);
  for (const BondPair& b : s.bonds.pairs()) REQUIRE(s.particles.grain[b.i] == s.particles.grain[b.j]);
  // each grain bonds all its pairs within 1.5 d; r0 stress-free
  REQUIRE(s.bonds.count() > 0);
  for (const BondPair& b : s.bonds.pairs()) {
    const double len = norm(s.box.minimum_image(s.particles.x[b.j] - s.particles.x[b.i]));
    REQUIRE(b.r0 == len);
    REQUIRE(len < 1.5);
  }
  // the box grew, slightly: the DEM spheres have diameter 2R while grain
  // particles are centred within R (up to the wall's compliance), so two
  // grains touch at centre distances of at most 2R + d: the expansion lies
  // between 1 and (2R + d)/(2R) = 7/6
  REQUIRE(r.expansion > 1.0);
  REQUIRE(r.expansion < 7.0 / 6.0);
  REQUIRE(r.phi == Approx(16 * 4.0 / 3.0 * M_PI * 27.0 / s.box.volume()).epsilon(1e-12));
  std::printf(
      "16 grains R = 3: %zu particles, %.3f bonds per particle, DEM phi %.4f, expansion %.5f, phi (hulls of R) %.4f\n",
      s.size(), r.bonds_per_particle, r.dem_phi, r.expansion, r.phi);
}

TEST_CASE("Every builder's scene survives a LAMMPS data file round trip", "[build]") {
  const std::string path = std::string("/tmp/gp_test_builders_") + std::to_string(::getpid()) + ".data";
  auto round_trip = [&](const System& s) {
    write_lammps_data(s, path);
    const System t = read_lammps_data(path);
    REQUIRE(t.size() == s.size());
    REQUIRE(t.bonds.count() == s.bonds.count());
    REQUIRE(same_positions(s, t));
    for (std::size_t i = 0; i < s.size(); ++i) {
      REQUIRE(t.particles.id[i] == s.particles.id[i]);
      REQUIRE(t.particles.grain[i] == s.particles.grain[i]);
    }
    // the reader takes r0 as the length at load: the built lengths, exactly
    const auto a = s.bonds.pairs(), b = t.bonds.pairs();
    for (std::size_t k = 0; k < a.size(); ++k) {
      REQUIRE(a[k].i == b[k].i);
      REQUIRE(a[k].j == b[k].j);
      REQUIRE(b[k].r0 == Approx(a[k].r0).epsilon(1e-14));
    }
  };
  round_trip(bulk_solid(5.0, 1));
  round_trip(grain(3.0, 1));
  std::remove(path.c_str());
}

TEST_CASE("The same seed gives the same packing of grains bit for bit - another seed differs", "[build][long]") {
  const System a = grain_packing(8, 3.0, 21);
  const System b = grain_packing(8, 3.0, 21);
  REQUIRE(same_positions(a, b));
  REQUIRE(a.bonds.pairs().size() == b.bonds.pairs().size());
  const System c = grain_packing(8, 3.0, 22);
  REQUIRE_FALSE(same_positions(a, c));
}

TEST_CASE("grainpress build writes the scene and reports it as JSON", "[build]") {
  const std::string out = std::string("/tmp/gp_test_build_cli_") + std::to_string(::getpid());
  const std::string cmd = std::string(GP_BINARY) +
                          " build grain --radius 3 --seed 4 --json --phi-points 100000 --out " + out + ".data >" + out +
                          ".json 2>" + out + ".err";
  REQUIRE(std::system(cmd.c_str()) == 0);
  std::ifstream f(out + ".json");
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string json = ss.str();
  INFO(json);
  for (const char* key : {"\"particles\"", "\"bonds\"", "\"bonds_per_particle\"", "\"phi\""})
    REQUIRE(json.find(key) != std::string::npos);
  const System s = read_lammps_data(out + ".data");
  REQUIRE(json.find("\"particles\": " + std::to_string(s.size()) + ",") != std::string::npos);
  REQUIRE(json.find("\"bonds\": " + std::to_string(s.bonds.count()) + ",") != std::string::npos);
  // bad input: a clear error and a non-zero exit
  const std::string bad =
      std::string(GP_BINARY) + " build bulk --side 6 --out /nonexistent-dir/x.data >/dev/null 2>" + out + ".err";
  REQUIRE(std::system(bad.c_str()) != 0);
  std::ifstream e(out + ".err");
  std::stringstream es;
  es << e.rdbuf();
  REQUIRE(es.str().find("nonexistent-dir") != std::string::npos);
  for (const char* ext : {".data", ".json", ".err"}) std::remove((out + ext).c_str());
}

TEST_CASE("A solid repeated 2 x 2 x 2 has 8 times its particles and bonds - every bond as long as its original",
          "[build]") {
  const System one = bulk_solid(5.0, 1);
  const System big = replicated(one, 2);
  REQUIRE(big.size() == 8 * one.size());
  REQUIRE(big.bonds.count() == 8 * one.bonds.count());
  CHECK(big.box.lx == 2 * one.box.lx);
  // each bond joins the copy of j at x_i + (minimum image of x_j - x_i): its
  // length in the big box is the original's, to round-off of the shifted
  // coordinates (positions up to 10 d, so 1e-12 d is thousands of ulps)
  double worst = 0.0;
  for (const gp::BondPair& b : big.bonds.pairs()) {
    const double r = gp::norm(big.box.minimum_image(big.particles.x[b.j] - big.particles.x[b.i]));
    worst = std::max(worst, std::abs(r - b.r0));
  }
  CHECK(worst < 1e-12);
}
