// The packing fraction phi by Monte Carlo integration (paper Sec. 3.1):
// closed forms (lattices, a cube and an octahedron as grain hulls), brute
// force, and the honesty of the reported statistical error.
#include <omp.h>
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <vector>

#include "core/measure/packing_fraction.hpp"
#include "core/measure/sobol.hpp"
#include "core/measure/solid_index.hpp"
#include "core/system/system.hpp"

using gp::PhiOptions;
using gp::Vec3;

namespace {

const double pi = std::acos(-1.0);
const double v_sphere = pi / 6.0;  // volume of a particle of diameter d = 1

gp::System make_system(const gp::Box& box, double d = 1.0) {
  gp::System s;
  s.box = box;
  s.model.d = d;
  return s;
}
void add(gp::System& s, const Vec3& x, int grain = 0) {
  Vec3 w = x;
  std::array<int, 3> img{0, 0, 0};
  s.box.wrap(w, img);  // particles live in the primary cell, as after a neighbour rebuild
  s.particles.add(std::int64_t(s.size() + 1), w, grain);
}

// Simple cubic lattice, spacing a, n^3 particles, in a cell of edge n a
// with tilt factors (xy, xz, yz) in units of the edge.
gp::System sc_lattice(int n, double a, double txy = 0, double txz = 0, double tyz = 0) {
  gp::Box box = gp::Box::cube(n * a);
  box.xy = txy * n * a;
  box.xz = txz * n * a;
  box.yz = tyz * n * a;
  gp::System s = make_system(box);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) add(s, box.to_cartesian({(i + 0.5) / n, (j + 0.5) / n, (k + 0.5) / n}));
  return s;
}

// Smallest distance between two particles (all periodic images), brute force.
double min_distance(const gp::System& s) {
  double m = 1e300;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j)
      m = std::min(m, gp::norm(s.box.minimum_image(s.particles.x[j] - s.particles.x[i])));
  return m;
}

PhiOptions opts(std::size_t n, PhiOptions::Sampler sm, std::uint64_t seed = 1) {
  PhiOptions o;
  o.points = n;
  o.sampler = sm;
  o.seed = seed;
  return o;
}

// A rotation (unit quaternion from three angles), for shapes not aligned with the axes.
struct Rotation {
  double m[3][3];
  explicit Rotation(double a, double b, double c) {
    const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b), cc = std::cos(c),
                 sc = std::sin(c);
    const double r[3][3] = {{ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc},
                            {sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc},
                            {-sb, cb * sc, cb * cc}};
    std::memcpy(m, r, sizeof m);
  }
  Vec3 operator()(const Vec3& v) const {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
  }
  Vec3 inverse(const Vec3& v) const {
    return {m[0][0] * v.x + m[1][0] * v.y + m[2][0] * v.z, m[0][1] * v.x + m[1][1] * v.y + m[2][1] * v.z,
            m[0][2] * v.x + m[1][2] * v.y + m[2][2] * v.z};
  }
};

}  // namespace

TEST_CASE("The Sobol points are Joe and Kuo's and form a digital net of strength 1", "[phi]") {
  const gp::Sobol3 sob;
  // The first 8 points in Gray-code order as published (scipy.stats.qmc.Sobol,
  // scramble=False, which uses the same Joe-Kuo direction numbers).
  const double ref[8][3] = {{0, 0, 0},
                            {0.5, 0.5, 0.5},
                            {0.75, 0.25, 0.25},
                            {0.25, 0.75, 0.75},
                            {0.375, 0.375, 0.625},
                            {0.875, 0.875, 0.125},
                            {0.625, 0.125, 0.875},
                            {0.125, 0.625, 0.375}};
  gp::Sobol3::Point x = sob.gray(0);
  for (int i = 0; i < 8; ++i) {
    if (i > 0) sob.step(x, i);
    CHECK(x == sob.gray(i));  // stepping and direct computation agree exactly
    for (int k = 0; k < 3; ++k) CHECK(gp::Sobol3::to_unit(x[k]) == ref[i][k]);
  }
  // Net property of the first 2^m points (exact, by counting): every
  // elementary box of volume 2^-(m-1) holds exactly 2 points (t = 1: the
  // degrees of the three polynomials minus one sum to 1), and in dimensions
  // 1-2 every elementary box of volume 2^-m exactly one (a (0,2)-sequence).
  const int m = 10;
  auto top = [](std::uint32_t u, int bits) { return bits ? std::size_t(u >> (32 - bits)) : std::size_t(0); };
  const std::size_t n = std::size_t(1) << m;
  std::vector<gp::Sobol3::Point> p(n);
  for (std::size_t i = 0; i < n; ++i) p[i] = sob.natural(i);
  bool net3 = true, net2 = true;
  for (int a = 0; a <= m - 1; ++a)
    for (int b = 0; a + b <= m - 1; ++b) {
      const int c = m - 1 - a - b;
      std::vector<int> count(n / 2, 0);
      for (const auto& q : p) ++count[(top(q[0], a) << (b + c)) | (top(q[1], b) << c) | top(q[2], c)];
      for (int v : count) net3 = net3 && v == 2;
    }
  for (int a = 0; a <= m; ++a) {
    const int b = m - a;
    std::vector<int> count(n, 0);
    for (const auto& q : p) ++count[(top(q[0], a) << b) | top(q[1], b)];
    for (int v : count) net2 = net2 && v == 1;
  }
  CHECK(net3);
  CHECK(net2);
}

TEST_CASE("phi of a simple cubic lattice of spheres is (pi/6)/a^3", "[phi]") {
  // Spacing a = 1.25 > d: spheres do not overlap, phi = (pi/6)/a^3 exactly.
  const double a = 1.25, exact = v_sphere / (a * a * a);
  const bool tilted = GENERATE(false, true);
  // The tilted cell carries the same lattice sheared; it stays non-overlapping (checked).
  const gp::System s = tilted ? sc_lattice(8, a, 0.25, -0.2, 0.15) : sc_lattice(8, a);
  REQUIRE(min_distance(s) > 1.0);
  for (auto sm : {PhiOptions::Sampler::random, PhiOptions::Sampler::sobol}) {
    const gp::PhiResult r = gp::measure_phi(s, opts(1'000'000, sm, 7));
    INFO("tilted " << tilted << " sampler " << int(sm) << " phi " << r.phi << " +- " << r.phi_err << " exact "
                   << exact);
    CHECK(r.points == 1'000'000);
    CHECK(r.phi_err > 0);
    CHECK(std::abs(r.phi - exact) < 3 * r.phi_err);  // 3 standard errors (statistics)
  }
}

TEST_CASE("phi counts the convex hull of a grain: a cube across the periodic boundary", "[phi]") {
  // Grain 1 = the 8 vertices of a cube of side s = 3 plus its centre, rotated,
  // centred on a corner of the cell so that it straddles every face.
  // Solid = cube U 8 vertex spheres U centre sphere. A vertex sphere (r = 1/2 < s)
  // has exactly its 1/8 octant inside the cube; vertex spheres are s >= d apart,
  // so their outer parts are disjoint; the centre sphere is 1.5 > r from every
  // face. Volume = s^3 + 8 (7/8) (pi/6) d^3 = 27 + 7 pi/6.
  const double side = 3.0, exact_v = side * side * side + 7.0 * v_sphere;
  const bool tilted = GENERATE(false, true);
  gp::Box box = gp::Box::cube(6.0);
  if (tilted) {
    box.xy = 1.5;
    box.yz = -1.0;
  }
  gp::System s = make_system(box);
  const Rotation rot(0.3, 0.7, -0.4);
  add(s, {0, 0, 0}, 1);  // first member: the grain is unwrapped around the centre
  for (int m = 0; m < 8; ++m) add(s, rot({(m & 1 ? 1.5 : -1.5), (m & 2 ? 1.5 : -1.5), (m & 4 ? 1.5 : -1.5)}), 1);
  const double exact = exact_v / box.volume();

  // Every verdict against the closed-form geometry (points within 1e-9 of a
  // boundary are skipped: round-off decides those).
  const gp::SolidIndex idx(s);
  CHECK(idx.hulls() == 1);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int mismatch = 0, inside = 0;
  for (int t = 0; t < 200'000; ++t) {
    const Vec3 f{u(rng), u(rng), u(rng)};
    // The vertex spheres reach 2.6 + 0.5 > 3 = half the cell: look at all 27 images.
    double cube = 1e300, sph = 1e300;  // signed distances-like, < 0 inside
    for (int im = 0; im < 27; ++im) {
      const Vec3 x =
          box.to_cartesian(f) - box.lo + box.h_times({double(im % 3 - 1), double(im / 3 % 3 - 1), double(im / 9 - 1)});
      const Vec3 y = rot.inverse(x);
      cube = std::min(cube, std::max({std::abs(y.x), std::abs(y.y), std::abs(y.z)}) - 1.5);
      sph = std::min(sph, gp::norm(x) - 0.5);
      for (int m = 0; m < 8; ++m)
        sph =
            std::min(sph, gp::norm(x - rot({(m & 1 ? 1.5 : -1.5), (m & 2 ? 1.5 : -1.5), (m & 4 ? 1.5 : -1.5)})) - 0.5);
    }
    if (std::abs(cube) < 1e-9 || std::abs(sph) < 1e-9) continue;
    const bool truth = cube < 0 || sph < 0;
    inside += truth;
    mismatch += truth != idx.solid_fractional(f);
  }
  CHECK(mismatch == 0);
  CHECK(inside > 0);
  for (auto sm : {PhiOptions::Sampler::random, PhiOptions::Sampler::sobol}) {
    const gp::PhiResult r = gp::measure_phi(s, opts(1'000'000, sm, 3));
    INFO("tilted " << tilted << " phi " << r.phi << " +- " << r.phi_err << " exact " << exact);
    CHECK(r.hulls == 1);
    CHECK(std::abs(r.phi - exact) < 3 * r.phi_err);  // 3 standard errors (statistics)
  }
}

TEST_CASE("phi of a grain listed from a surface particle whose far side is beyond half the cell", "[phi]") {
  // The cube of the test above (side 3, rotated, plus its centre) in a cell of
  // edge 6, but listed from a vertex: the opposite vertex is 3 sqrt(3) = 5.2 away,
  // more than half the cell (3) in some component, while every particle is
  // within 2.6 < 3 of the centre. Unwrapped about the first particle, the far
  // side would fold back through the boundary (8 grains of R = 3 d meet this
  // from phi ~ 0.5 on: phi came out 0.0215 low here); unwrapped about the
  // centre, the hull is the cube. (A plain mean iterated from the first particle
  // settles here on a wrong unwrap that is its own fixed point; the circular
  // mean the hull code starts from does not.)
  const double side = 3.0, exact_v = side * side * side + 7.0 * v_sphere;
  gp::System s = make_system(gp::Box::cube(6.0));
  const Rotation rot(0.3, 0.7, -0.4);
  const Vec3 shift{2.2, 2.9, 3.1};  // anywhere in the cell
  for (int m = 7; m >= 0; --m)
    add(s, shift + rot({(m & 1 ? 1.5 : -1.5), (m & 2 ? 1.5 : -1.5), (m & 4 ? 1.5 : -1.5)}), 1);
  add(s, shift, 1);
  double far = 0;  // largest component of a true (unwrapped) displacement from the first particle
  for (int m = 0; m < 8; ++m) {
    const Vec3 d = rot({(m & 1 ? 1.5 : -1.5), (m & 2 ? 1.5 : -1.5), (m & 4 ? 1.5 : -1.5)}) - rot({1.5, 1.5, 1.5});
    far = std::max({far, std::abs(d.x), std::abs(d.y), std::abs(d.z)});
  }
  REQUIRE(far > 3.0);  // the case this test is about: some component beyond half the cell
  const double exact = exact_v / s.box.volume();
  for (auto sm : {PhiOptions::Sampler::random, PhiOptions::Sampler::sobol}) {
    const gp::PhiResult r = gp::measure_phi(s, opts(1'000'000, sm, 5));
    INFO("phi " << r.phi << " +- " << r.phi_err << " exact " << exact);
    CHECK(r.hulls == 1);
    CHECK(std::abs(r.phi - exact) < 3 * r.phi_err);  // 3 standard errors (statistics)
  }
}

TEST_CASE("phi of an octahedral grain with interior particles is its hull volume", "[phi]") {
  // Vertices at distance L = 2.5 on the (rotated) axes plus 30 random interior
  // particles, tiny diameter d = 0.01 so that the spheres add < 1e-5 of the
  // volume: phi = (4/3) L^3 / V. Straddles the boundary of a triclinic cell.
  const double L = 2.5;
  gp::Box box = gp::Box::cube(6.0);
  box.xz = 2.0;
  box.lo = {-3, -3, -3};
  gp::System s = make_system(box, 0.01);
  const Rotation rot(1.1, -0.3, 0.5);
  const Vec3 c{2.9, -2.8, 2.7};  // near a corner of the cell
  add(s, c, 4);
  for (int k = 0; k < 3; ++k)
    for (double sg : {-1.0, 1.0}) {
      Vec3 e{0, 0, 0};
      e[k] = sg * L;
      add(s, c + rot(e), 4);
    }
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-L, L);
  for (int t = 0; t < 30;) {
    const Vec3 y{u(rng), u(rng), u(rng)};
    if (std::abs(y.x) + std::abs(y.y) + std::abs(y.z) < 0.9 * L) {
      add(s, c + rot(y), 4);
      ++t;
    }
  }
  const double exact = 4.0 / 3.0 * L * L * L / box.volume();
  const gp::SolidIndex idx(s);
  int mismatch = 0;
  std::uniform_real_distribution<double> f01(0.0, 1.0);
  for (int t = 0; t < 200'000; ++t) {
    const Vec3 f{f01(rng), f01(rng), f01(rng)};
    const Vec3 y = rot.inverse(box.minimum_image(box.to_cartesian(f) - c));
    const double octa = std::abs(y.x) + std::abs(y.y) + std::abs(y.z) - L;
    if (std::abs(octa) < 0.02) continue;  // skip the boundary layer the tiny spheres may cover
    mismatch += (octa < 0) != idx.solid_fractional(f);
  }
  CHECK(mismatch == 0);
  const gp::PhiResult r = gp::measure_phi(s, opts(1'000'000, PhiOptions::Sampler::random, 9));
  INFO("phi " << r.phi << " +- " << r.phi_err << " exact " << exact);
  CHECK(std::abs(r.phi - exact) < 3 * r.phi_err);  // 3 standard errors (statistics; spheres < 1e-5)
}

TEST_CASE("A grain of fewer than four or of coplanar particles has no hull - its spheres still count", "[phi]") {
  gp::System s = make_system(gp::Box::cube(5.0));
  add(s, {1, 1, 1}, 2);
  add(s, {2.5, 1, 1}, 2);
  add(s, {1, 2.5, 1}, 2);
  // and a grain of five coplanar particles (z = 3.5): its hull has no volume either
  for (int i = 0; i < 5; ++i) add(s, {1.0 + 1.2 * i, 1.0 + 0.7 * (i % 2) + 1.5 * (i / 3), 3.5}, 3);
  REQUIRE(min_distance(s) >= 1.0);
  const gp::PhiResult r = gp::measure_phi(s, opts(400'000, PhiOptions::Sampler::random));
  CHECK(r.hulls == 0);
  CHECK(r.flat_grains == 2);
  const double exact = 8 * v_sphere / 125.0;
  CHECK(std::abs(r.phi - exact) < 3 * r.phi_err);  // 3 standard errors
}

TEST_CASE("phi of overlapping random spheres agrees with a brute-force count", "[phi]") {
  // 1500 spheres at number density 0.87 overlap heavily (phi near 1 - exp(-n pi/6)).
  // Brute force: a different generator (mt19937_64) and an O(N) minimum-image
  // test per point; both estimates have binomial errors, and must agree within
  // 3 combined standard errors. Every verdict of the grid is also compared
  // with the naive test on the same points.
  gp::Box box = gp::Box::cube(12.0);
  box.xy = 3.0;
  box.yz = 2.0;
  gp::System s = make_system(box);
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 1500; ++i) add(s, box.to_cartesian({u(rng), u(rng), u(rng)}));
  const gp::SolidIndex idx(s);
  const int nb = 100'000;
  int hits = 0, mismatch = 0;
  for (int t = 0; t < nb; ++t) {
    const Vec3 f{u(rng), u(rng), u(rng)};
    const Vec3 x = box.to_cartesian(f);
    double dmin = 1e300;
    for (const Vec3& c : s.particles.x) dmin = std::min(dmin, gp::norm2(box.minimum_image(x - c)));
    const bool in = dmin < 0.25;
    hits += in;
    if (std::abs(std::sqrt(dmin) - 0.5) > 1e-9) mismatch += in != idx.solid_fractional(f);
  }
  CHECK(mismatch == 0);
  const double pb = double(hits) / nb, eb = std::sqrt(pb * (1 - pb) / nb);
  for (auto sm : {PhiOptions::Sampler::random, PhiOptions::Sampler::sobol}) {
    const gp::PhiResult r = gp::measure_phi(s, opts(1'000'000, sm, 42));
    INFO("phi " << r.phi << " +- " << r.phi_err << " brute force " << pb << " +- " << eb);
    CHECK(std::abs(r.phi - pb) < 3 * std::hypot(r.phi_err, eb));  // 3 combined standard errors
  }
}

TEST_CASE("phi of non-overlapping random spheres is N (pi/6) d^3 / V", "[phi]") {
  // Random sequential addition: every accepted sphere is >= d from all others.
  gp::Box box = gp::Box::cube(12.0);
  box.xz = -2.5;
  gp::System s = make_system(box);
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  while (s.size() < 700) {
    const Vec3 x = box.to_cartesian({u(rng), u(rng), u(rng)});
    bool ok = true;
    for (const Vec3& c : s.particles.x) ok = ok && gp::norm2(box.minimum_image(x - c)) >= 1.0;
    if (ok) add(s, x);
  }
  const double exact = 700 * v_sphere / box.volume();
  for (auto sm : {PhiOptions::Sampler::random, PhiOptions::Sampler::sobol}) {
    const gp::PhiResult r = gp::measure_phi(s, opts(1'000'000, sm, 5));
    INFO("phi " << r.phi << " +- " << r.phi_err << " exact " << exact);
    CHECK(std::abs(r.phi - exact) < 3 * r.phi_err);  // 3 standard errors
  }
}

TEST_CASE("The reported error of phi matches the spread over seeds", "[phi]") {
  // 20 seeds on the lattice with exact phi: chi^2 = sum ((phi - exact)/err)^2.
  // random: chi^2 has 20 degrees of freedom; its 0.1% and 99.9% quantiles are
  // 5.92 and 45.3, so chi^2/20 must lie in [0.30, 2.27].
  // sobol: err is itself estimated from 16 replicas, so each term is a
  // Student t^2 with 15 dof (mean 15/13 = 1.15, sd of the mean of 20: 0.41);
  // we accept [0.25, 2.6] (about -2.2 and +3.5 sd; t^2 tails are heavy upward).
  const double a = 1.25, exact = v_sphere / (a * a * a);
  const gp::System s = sc_lattice(6, a);
  for (auto sm : {PhiOptions::Sampler::random, PhiOptions::Sampler::sobol}) {
    double chi2 = 0.0;
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      const gp::PhiResult r = gp::measure_phi(s, opts(1 << 17, sm, seed));
      chi2 += std::pow((r.phi - exact) / r.phi_err, 2);
    }
    const double lo = sm == PhiOptions::Sampler::random ? 0.30 : 0.25;
    const double hi = sm == PhiOptions::Sampler::random ? 2.27 : 2.6;
    INFO("sampler " << int(sm) << " chi2/dof " << chi2 / 20);
    WARN("phi error honesty, sampler " << (sm == PhiOptions::Sampler::random ? "random" : "sobol")
                                       << ": chi2/dof = " << chi2 / 20 << " over 20 seeds");
    CHECK(chi2 / 20 >= lo);
    CHECK(chi2 / 20 <= hi);
  }
}

TEST_CASE("phi has the same bits for any number of threads", "[phi]") {
  // Grains (cubes of a lattice) and loose spheres; verdicts are counted as integers.
  gp::System s = sc_lattice(12, 1.02);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3 f = s.box.to_fractional(s.particles.x[i]);
    const int g = int(f.x * 3) + 3 * int(f.y * 3) + 9 * int(f.z * 3);
    s.particles.grain[i] = g % 5 == 0 ? 0 : g + 1;
  }
  const int saved = omp_get_max_threads();
  for (auto sm : {PhiOptions::Sampler::random, PhiOptions::Sampler::sobol}) {
    omp_set_num_threads(1);
    const gp::PhiResult r1 = gp::measure_phi(s, opts(300'000, sm, 13));
    omp_set_num_threads(2);
    const gp::PhiResult r2 = gp::measure_phi(s, opts(300'000, sm, 13));
    omp_set_num_threads(3);
    const gp::PhiResult r3 = gp::measure_phi(s, opts(300'000, sm, 13));
    CHECK(r1.hulls == 21);
    CHECK(std::memcmp(&r1.phi, &r2.phi, sizeof(double)) == 0);
    CHECK(std::memcmp(&r1.phi_err, &r2.phi_err, sizeof(double)) == 0);
    CHECK(std::memcmp(&r1.phi, &r3.phi, sizeof(double)) == 0);
    // and a different seed gives a different estimate
    CHECK(gp::measure_phi(s, opts(300'000, sm, 14)).phi != r1.phi);
  }
  omp_set_num_threads(saved);
}

TEST_CASE("The error of phi falls as N^-1/2 for random points and faster for Sobol", "[phi]") {
  // Non-overlapping random spheres, so the exact phi = N (pi/6)/V is known
  // and the true error of each estimate is its deviation from it. At each N
  // the rms deviation over 16 seeds is the measured error; the slope of
  // log(rms) against log(N) over N = 2^12 .. 2^20 is fitted by least squares.
  // Random points: err = sqrt(phi(1-phi)/N), slope -1/2. Randomised Sobol
  // (Cranley-Patterson shifts) for an integrand with a smooth discontinuity
  // in 3-d converges as N^(-1/2 - 1/(2*3)) = N^-2/3.
  // Statistics of the bounds: the rms of 16 deviations has a relative
  // standard deviation of about 1/sqrt(2*16) = 0.18, so the fitted slope over
  // five points 4x apart has a standard error of 0.18 / (ln 4 sqrt(10)) =
  // 0.04; the bounds below are 3.5 of those (0.15) around the expected slope.
  // (A lattice with a dyadic period is a poor case for Sobol: resonance.)
  gp::System s = make_system(gp::Box::cube(10.0));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  while (s.size() < 400) {
    const Vec3 x{u(rng), u(rng), u(rng)};
    bool ok = true;
    for (const Vec3& c : s.particles.x) ok = ok && gp::norm2(s.box.minimum_image(x - c)) >= 1.0;
    if (ok) add(s, x);
  }
  const double exact = 400 * v_sphere / 1000.0;
  constexpr int seeds = 16;
  auto slope = [&](PhiOptions::Sampler sm, double* stated_over_rms) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    int m = 0;
    double worst_ratio = 1.0;
    for (std::size_t n = std::size_t(1) << 12; n <= (std::size_t(1) << 20); n <<= 2) {
      double sum2 = 0, stated2 = 0;
      for (int k = 0; k < seeds; ++k) {
        const gp::PhiResult r = gp::measure_phi(s, opts(n, sm, std::uint64_t(101 + k)));
        sum2 += (r.phi - exact) * (r.phi - exact);
        stated2 += r.phi_err * r.phi_err;
      }
      const double rms = std::sqrt(sum2 / seeds), stated = std::sqrt(stated2 / seeds);
      WARN("sampler " << int(sm) << " N = " << n << ": rms deviation " << rms << ", stated error " << stated);
      if (std::abs(std::log(stated / rms)) > std::abs(std::log(worst_ratio))) worst_ratio = stated / rms;
      const double x = std::log(double(n)), y = std::log(rms);
      sx += x, sy += y, sxx += x * x, sxy += x * y, ++m;
    }
    *stated_over_rms = worst_ratio;
    return (m * sxy - sx * sy) / (m * sxx - sx * sx);
  };
  double ratio_r = 0, ratio_s = 0;
  const double slope_r = slope(PhiOptions::Sampler::random, &ratio_r);
  const double slope_s = slope(PhiOptions::Sampler::sobol, &ratio_s);
  INFO("slopes: random " << slope_r << ", sobol " << slope_s);
  CHECK(slope_r > -0.5 - 0.15);
  CHECK(slope_r < -0.5 + 0.15);
  CHECK(slope_s < -0.5);  // faster than random points
  CHECK(slope_s > -2.0 / 3.0 - 0.15);
  CHECK(slope_s < -2.0 / 3.0 + 0.15);
  // The stated error is an honest standard error: the rms deviation of 16
  // estimates is within a factor 1.7 of it (the 18% scatter at 3 standard
  // deviations, for the worst of the five N).
  CHECK(std::abs(std::log(ratio_r)) < std::log(1.7));
  CHECK(std::abs(std::log(ratio_s)) < std::log(1.7));
}

TEST_CASE("Bad options for phi are refused with a clear error", "[phi]") {
  gp::System s = sc_lattice(2, 1.5);
  CHECK_THROWS_AS(gp::measure_phi(s, opts(0, PhiOptions::Sampler::random)), std::invalid_argument);
  PhiOptions o = opts(1000, PhiOptions::Sampler::sobol);
  o.replicas = 1;
  CHECK_THROWS_AS(gp::measure_phi(s, o), std::invalid_argument);
  o = opts(1000, PhiOptions::Sampler::random);
  o.bin_width = 0;
  CHECK_THROWS_AS(gp::measure_phi(s, o), std::invalid_argument);
  s.model.d = -1;
  CHECK_THROWS_AS(gp::measure_phi(s, opts(1000, PhiOptions::Sampler::random)), std::invalid_argument);
}
