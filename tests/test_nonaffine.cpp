// Non-affine displacement: zero (to round-off) for a perfect lattice under
// affine compaction, where every particle is a centre of inversion and feels
// no force; non-zero for a disordered solid, and there the unwrapped
// displacement is the affine map plus the tracked part; it survives the
// spatial sort; its statistics are the plain mean, RMS and max of |u|.
#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <random>

#include "core/integrate/velocity_verlet.hpp"
#include "core/measure/nonaffine.hpp"
#include "core/system/system.hpp"
#include "scenes.hpp"

using namespace gp;

namespace {

using gp::test::compaction;
using gp::test::jiggled_fcc;

}  // namespace

TEST_CASE("A perfect lattice under affine compaction has no non-affine displacement", "[nonaffine]") {
  System s = jiggled_fcc(3, 1.0, 0.0, 1.2, 1);
  start_nonaffine_tracking(s);
  Integrator integ = compaction(s, 1e-3);
  integ.run(s, 200);  // per-edge strain 2e-2: affine displacements up to ~0.04 d
  const NonaffineStats st = nonaffine_stats(s);
  // Forces cancel only to round-off (relative 1e-16 of bond forces ~2e-2 k d),
  // integrated over 200 steps of dt^2 = 1e-2: far below 1e-12 d.
  CHECK(st.max < 1e-12);
  CHECK(st.mean <= st.rms);
  CHECK(st.rms <= st.max);
}

TEST_CASE("A disordered solid under compaction moves non-affinely - by its unwrapped displacement minus the affine map",
          "[nonaffine]") {
  System s = jiggled_fcc(3, 1.0, 0.2, 1.5, 5);
  std::vector<Vec3> x0(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) x0[i] = s.box.unwrap(s.particles.x[i], s.particles.image[i]);
  const Box box0 = s.box;
  start_nonaffine_tracking(s);
  Integrator integ = compaction(s, 1e-3);
  integ.run(s, 200);
  const NonaffineStats st = nonaffine_stats(s);
  CHECK(st.mean > 1e-4);  // 8 orders above the lattice's round-off
  CHECK(st.mean <= st.rms);
  CHECK(st.rms <= st.max);
  // x(t) = c + lambda (x0 - c) + (sum of drifts, each scaled by the remaps
  // that followed it): the difference from the tracked sum is at most the
  // total strain (1 - lambda, 2e-2) times the path length, which for this
  // slow creep is |u| <= max |u| (measured: 0.46 of that bound).
  const double lambda = s.box.lx / box0.lx;
  const Vec3 c = box0.centre();
  double worst = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3 x = s.box.unwrap(s.particles.x[i], s.particles.image[i]);
    const Vec3 u = x - (c + lambda * (x0[i] - c));
    worst = std::max(worst, norm(u - s.nonaffine[i]) / ((1 - lambda) * st.max + 1e-15));
  }
  CHECK(worst <= 1.0);
}

TEST_CASE("The spatial sort keeps each particle's non-affine displacement", "[nonaffine]") {
  System s = jiggled_fcc(3, 1.0, 0.2, 1.5, 9);
  start_nonaffine_tracking(s);
  Integrator integ = compaction(s, 1e-3);
  integ.run(s, 50);
  std::map<std::int64_t, Vec3> by_id;
  for (std::size_t i = 0; i < s.size(); ++i) by_id[s.particles.id[i]] = s.nonaffine[i];
  // scramble first so that the sort certainly moves particles
  std::vector<std::size_t> reverse(s.size());
  for (std::size_t k = 0; k < s.size(); ++k) reverse[k] = s.size() - 1 - k;
  s.particles.permute(reverse);
  s.bonds.permute(reverse);
  std::vector<Vec3> moved(s.size());
  for (std::size_t k = 0; k < s.size(); ++k) moved[k] = s.nonaffine[reverse[k]];
  s.nonaffine = moved;
  s.sort_spatially();
  REQUIRE(s.nonaffine.size() == s.size());
  bool moved_any = false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    CHECK(s.nonaffine[i] == by_id.at(s.particles.id[i]));
    moved_any |= s.particles.id[i] != std::int64_t(s.size() - i);
  }
  CHECK(moved_any);
}

TEST_CASE("Non-affine statistics are the mean - RMS and max of |u| over particles", "[nonaffine]") {
  System s;
  s.box = Box::cube(10);
  for (int i = 0; i < 4; ++i) s.particles.add(i + 1, {1.0 + 2 * i, 5, 5});
  CHECK_THROWS_WITH(nonaffine_stats(s), Catch::Contains("not started"));
  start_nonaffine_tracking(s);
  REQUIRE(s.nonaffine.size() == 4);
  s.nonaffine = {{3, 4, 0}, {0, 0, 0}, {0, -1, 0}, {2, 3, 6}};  // |u| = 5, 0, 1, 7
  const NonaffineStats st = nonaffine_stats(s);
  CHECK(st.mean == 13.0 / 4);
  CHECK(st.rms == std::sqrt(75.0 / 4));
  CHECK(st.max == 7.0);
  stop_nonaffine_tracking(s);
  CHECK(s.nonaffine.empty());
}
