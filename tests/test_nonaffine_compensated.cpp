// The non-affine displacement is summed with compensation (issue 24): free
// particles at constant velocity travel 1e5 d in 1e6 steps, where the exact
// displacement is K fl(dt v) (no force: every step adds the same drift); the
// plain running sum is off by microns of d, the compensated one by an ulp.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cfloat>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "campaign/checkpoint/checkpoint.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/measure/nonaffine.hpp"
#include "core/system/system.hpp"
#include "scenes.hpp"

using namespace gp;

namespace {

constexpr double u_double = DBL_EPSILON / 2;  // unit round-off, 1.1e-16

struct Errors {
  double plain = 0, compensated = 0, bound = 0;
};

// Particles 2 d apart with no effects at all (no force), velocities of
// about 1 d/tau, K steps of dt 0.1 through Integrator::run (the fused pass)
// or Integrator::step (the plain kick and drift).
Errors travel(std::int64_t K, bool fused) {
  System s = gp::test::cubic_lattice(2, 2.0);
  s.effects = Effects{};
  const double speeds[8][3] = {{1, 0.3, -0.7},     {-1.0 / 3, 0.9, 0.1},     {0.7, -0.7, 0.7}, {std::sqrt(0.5), 0, 0.2},
                               {-0.99, 0.01, 0.5}, {0.123456789, -1.1, 0.3}, {0.6, 0.6, -0.6}, {-0.25, 0.75, 1.0 / 7}};
  for (std::size_t i = 0; i < s.size(); ++i) s.particles.v[i] = {speeds[i][0], speeds[i][1], speeds[i][2]};
  start_nonaffine_tracking(s);
  Integrator integ;
  integ.dt = 0.1;
  if (fused) {
    for (std::int64_t done = 0; done < K; done += 64) integ.run(s, std::min<std::int64_t>(64, K - done));
  } else {
    for (std::int64_t k = 0; k < K; ++k) integ.step(s, false);
  }
  Errors e;
  using LD = long double;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3 u = nonaffine_displacement(s, i);
    for (int a = 0; a < 3; ++a) {
      const double v = s.particles.v[i][a];
      REQUIRE(v == speeds[i][a]);                 // no force: the velocity never changed
      const LD exact = LD(K) * LD(integ.dt * v);  // fl(dt v) added K times, the product in long double (64 bits)
      e.plain = std::max(e.plain, double(std::fabs(LD(s.nonaffine[i][a]) - exact)));
      e.compensated = std::max(e.compensated, double(std::fabs(LD(u[a]) - exact)));
      // Neumaier: |error| <= 2 u |sum| + O(K u^2) |terms|; the second is 1e-32 K here
      e.bound = std::max(e.bound, double(2 * LD(u_double) * std::fabs(exact)) + 1e-30);
    }
  }
  return e;
}

}  // namespace

TEST_CASE("The non-affine displacement over 1e5 d of travel is summed to an ulp - the plain sum is off by more",
          "[nonaffine]") {
  const Errors e = travel(1000000, true);
  INFO("after 1e6 steps: plain sum off by " << e.plain << " d, compensated by " << e.compensated << " d (bound "
                                            << e.bound << ")");
  CHECK(e.compensated <= e.bound);
  // The plain sum loses ~1 ulp of the sum per step (ulp(1e5) = 1.5e-11): more than a thousand of the bound.
  CHECK(e.plain > 1000 * e.bound);
}

TEST_CASE("The plain step path sums the non-affine displacement with compensation too", "[nonaffine]") {
  const Errors e = travel(100000, false);
  INFO("after 1e5 steps: plain sum off by " << e.plain << " d, compensated by " << e.compensated << " d (bound "
                                            << e.bound << ")");
  CHECK(e.compensated <= e.bound);
  CHECK(e.plain > 10 * e.bound);
}

TEST_CASE("A checkpoint keeps the non-affine compensation - a resumed sum goes on with the same bits",
          "[nonaffine][checkpoint]") {
  System s = gp::test::cubic_lattice(2, 2.0);
  s.effects = Effects{};
  for (std::size_t i = 0; i < s.size(); ++i) s.particles.v[i] = {0.1 * double(i) + 1.0 / 3, -0.7, 1.0 / 7};
  start_nonaffine_tracking(s);
  Integrator integ;
  integ.dt = 0.1;
  integ.run(s, 5000);
  bool any = false;
  for (const Vec3& c : s.nonaffine_comp) any |= c.x != 0 || c.y != 0 || c.z != 0;
  REQUIRE(any);  // there is something to keep
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() / ("gp_nonaffine_comp_" + std::to_string(::getpid()) + ".h5");
  gp::checkpoint::CheckpointExtra x;
  x.job_params = "test";
  gp::checkpoint::write_checkpoint(p, s, x);
  System r = gp::checkpoint::read_checkpoint(p).system;
  std::filesystem::remove(p);
  REQUIRE(r.nonaffine_comp.size() == s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    CHECK(std::memcmp(&r.nonaffine[i], &s.nonaffine[i], sizeof(Vec3)) == 0);
    CHECK(std::memcmp(&r.nonaffine_comp[i], &s.nonaffine_comp[i], sizeof(Vec3)) == 0);
  }
  Integrator again;
  again.dt = 0.1;
  integ.run(s, 3000);
  again.run(r, 3000);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3 a = nonaffine_displacement(s, i), b = nonaffine_displacement(r, i);
    CHECK(std::memcmp(&a, &b, sizeof(Vec3)) == 0);
  }
}
