// The adaptive rate schedule (issue 24): the rate chosen at each row from
// the pressure and density (inertial number I = rate d sqrt(rho / P) at or
// below its target, within its bounds, changing by at most a factor per
// row), the schedule it leaves behind, and on a bulk solid the slow
// constant-rate curve reproduced in fewer steps.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/backend/backend.hpp"
#include "core/build/bulk_solid.hpp"
#include "core/integrate/deformation.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/measure/thermo.hpp"
#include "scenes.hpp"

using namespace gp;

namespace {

// Round-off: a correctly rounded operation (+ - * / sqrt), and a decimal
// literal read into a double, is off by at most eps / 2 of its value.
constexpr double eps = std::numeric_limits<double>::epsilon();

AdaptiveRate bounds(double target, double lo, double hi, double factor = 1.25) {
  AdaptiveRate a;
  a.inertial_number = target;
  a.rate_min = lo;
  a.rate_max = hi;
  a.max_factor = factor;
  return a;
}

struct Row {
  double strain, pressure, rate;
};

struct Curve {
  std::vector<Row> rows;
  std::int64_t steps = 0;
};

// A compaction as the campaign's rows drive it: a row every `every` steps
// (thermo of the row's tallied step), and with `adaptive` the rate of the
// steps after each row from its pressure and density, from rate_min at step 0
// (the campaign's first segment); to a per-edge strain `until`.
Curve compact(System s, double rate, const AdaptiveRate* adaptive, double until, std::int64_t every = 50) {
  Integrator integ = gp::test::compaction(s, adaptive ? adaptive->rate_min : rate);
  integ.setup(s);
  Curve c;
  ForceTally t = gp::compute_forces(s, true);
  for (;;) {
    const Thermo th = measure_thermo(s, t);
    REQUIRE(std::isfinite(th.pressure));
    const double strain = integ.deformation.strain_at(s.time);
    if (adaptive) {
      const double now = integ.deformation.compaction.segments().back().rate;
      integ.deformation.change_rate(s.time, adaptive->next(now, th.pressure, mass_density(s), s.model.d));
    }
    c.rows.push_back({strain, th.pressure, integ.deformation.rate_at(s.time + 0.5 * integ.dt)});
    if (strain >= until) break;
    t = integ.run(s, every);
    c.steps += every;
  }
  return c;
}

// P at a per-edge strain, linear between the rows around it.
double pressure_at(const Curve& c, double strain) {
  for (std::size_t k = 1; k < c.rows.size(); ++k)
    if (c.rows[k].strain >= strain) {
      const Row& a = c.rows[k - 1];
      const Row& b = c.rows[k];
      return a.pressure + (b.pressure - a.pressure) * (strain - a.strain) / (b.strain - a.strain);
    }
  FAIL("strain " << strain << " beyond the curve");
  return 0;
}

}  // namespace

TEST_CASE(
    "The adaptive rate gives the target inertial number within its bounds - rate_min at zero or negative pressure",
    "[adaptive][integrate]") {
  const AdaptiveRate a = bounds(1e-4, 1e-9, 1e-4);
  const double rho = 1.23, d = 1.0;
  // I = rate d sqrt(rho / P) = 1e-4 at P = 0.01: rate = 1e-4 sqrt(0.01 / 1.23)
  // (to round-off: the rate and its expected value are each a quotient, its
  // square root and a product, d = 1 dividing exactly: six half-ulps apart at
  // most, 3 eps; I back from the rate: three more, a quotient, a root and a
  // product, the literals cancelling in sqrt(0.01 / rho) sqrt(rho / 0.01))
  const double rate = a.target(0.01, rho, d);
  CHECK(rate == Approx(1e-4 * std::sqrt(0.01 / rho)).epsilon(3 * eps));
  CHECK(rate * d * std::sqrt(rho / 0.01) == Approx(1e-4).epsilon(3 * eps));
  CHECK(a.target(0.0, rho, d) == 1e-9);
  CHECK(a.target(-0.3, rho, d) == 1e-9);
  CHECK(a.target(1e-30, rho, d) == 1e-9);  // the criterion asks for less: held at the bound
  CHECK(a.target(1e6, rho, d) == 1e-4);    // and for more
  CHECK(a.target(std::nan(""), rho, d) == 1e-9);
  // From one row to the next: at most the factor, up or down, and within the
  // bounds (to round-off: the literal 1e-6, its product or quotient by 1.25
  // and the literal expected, three half-ulps, within 2 eps).
  CHECK(a.next(1e-6, 1e6, rho, d) == Approx(1.25e-6).epsilon(2 * eps));
  CHECK(a.next(1e-6, 0.0, rho, d) == Approx(0.8e-6).epsilon(2 * eps));
  CHECK(a.next(0.9e-4, 1e6, rho, d) == 1e-4);
  CHECK(a.next(1.1e-9, 0.0, rho, d) == 1e-9);
  CHECK(a.next(rate, 0.01, rho, d) == rate);  // at its target it stays
  // At zero pressure it reaches rate_min from rate_max in ceil(ln(1e5) / ln(1.25)) = 52 rows and sits there.
  double r = 1e-4;
  int rows = 0;
  while (r > 1e-9) {
    r = a.next(r, 0.0, rho, d);
    ++rows;
  }
  CHECK(rows == 52);
  for (int k = 0; k < 10; ++k) CHECK(a.next(r, 0.0, rho, d) == 1e-9);
}

TEST_CASE("A change of rate continues the strain where it was - the steps after it go at the new rate",
          "[adaptive][integrate]") {
  StrainSchedule s = StrainSchedule::constant(1e-5);
  s.change_rate(100.0, 4e-5);
  s.change_rate(100.0, 2e-5);  // at the start of the segment just begun: it takes the rate instead
  s.change_rate(150.0, 2e-5);  // the same rate: nothing changes
  REQUIRE(s.segments().size() == 2);
  // Tolerances, round-off: a strain is the sum of its segments' strains,
  // each a rate (a rounded literal) times a difference of times, the
  // segments' starts being quotients and sums: at most 8 roundings a segment,
  // each at most eps / 2 of a strain no larger than the one checked; with
  // three segments and the expected value's 7 (its literals, products and
  // sums), under 32 half-ulps: 16 eps.
  const double strain_tol = 16 * eps;
  CHECK(s.strain_at(100.0) == Approx(1e-3).epsilon(strain_tol));
  CHECK(s.strain_at(150.0) == Approx(1e-3 + 50 * 2e-5).epsilon(strain_tol));
  CHECK(s.rate_at(99.0) == 1e-5);
  CHECK(s.rate_at(100.5) == 2e-5);
  s.change_rate(200.0, 1e-9);
  CHECK(s.segments().size() == 3);
  CHECK(s.strain_at(300.0) == Approx(1e-3 + 100 * 2e-5 + 100 * 1e-9).epsilon(strain_tol));
  StrainSchedule closed(std::vector<RateSegment>{{1e-5, 0.01}, {1e-4}});
  CHECK_THROWS_AS(closed.change_rate(2000.0, 0.0), std::invalid_argument);
  StrainSchedule none;
  CHECK_THROWS_AS(none.change_rate(1.0, 1e-5), std::logic_error);
}

TEST_CASE("At zero pressure the adaptive rate sits at rate_min", "[adaptive][integrate]") {
  // Particles 2 d apart, at rest: no force, no kinetic energy, P = 0 exactly
  // at every row while the box shrinks by 1e-9 per tau.
  System s = gp::test::cubic_lattice(4, 2.0);
  s.effects = Effects{};
  s.effects.contacts = true;
  const AdaptiveRate a = bounds(1e-4, 1e-9, 1e-4);
  const Curve c = compact(s, 0.0, &a, 1e-9 * 5 * 40);  // 40 rows of 50 steps of dt 0.1
  REQUIRE(c.rows.size() > 30);
  for (const Row& r : c.rows) {
    CHECK(r.pressure == 0.0);
    CHECK(r.rate == 1e-9);
  }
}

TEST_CASE(
    "On a bulk solid the adaptive rate reproduces the slow constant-rate curve in fewer steps - within its bounds",
    "[adaptive][integrate]") {
  // The appendix's scene at the tests' size (a 6 d cube of the bonded solid,
  // 266 particles, elastic bonds), to a per-edge strain of 0.01. Rates 1e-5
  // and 1e-6 differ by the dynamic part of P (the damping's share grows with
  // the rate); the adaptive rate, bounded by 1e-9 and 1e-5 with I = 1e-4,
  // starts at 1e-9 (P = 0 at rest) and climbs as P builds up, to 1e-5 from a
  // strain of about 3e-3 (I = 1e-4 at P = 3.7 x 3e-3).
  System s = bulk_solid(6.0, 1);
  s.model.eps_p = 1.0;
  s.sort_spatially();
  const double until = 0.01;
  const Curve fast = compact(s, 1e-5, nullptr, until);
  const Curve slow = compact(s, 1e-6, nullptr, until);
  const AdaptiveRate a = bounds(1e-4, 1e-9, 1e-5);
  const Curve adapt = compact(s, 0.0, &a, until);
  double by_rate = 0, by_adaptive = 0;
  const int samples = 5;
  for (int k = 1; k <= samples; ++k) {
    const double e = until * k / samples - 1e-4;
    const double pf = pressure_at(fast, e), ps = pressure_at(slow, e), pa = pressure_at(adapt, e);
    UNSCOPED_INFO("strain " << e << ": P at 1e-5 " << pf << ", at 1e-6 " << ps << ", adaptive " << pa);
    by_rate += (pf - ps) * (pf - ps);
    by_adaptive += (pa - ps) * (pa - ps);
  }
  by_rate = std::sqrt(by_rate / samples);
  by_adaptive = std::sqrt(by_adaptive / samples);
  INFO("RMS difference from the 1e-6 curve: 1e-5 " << by_rate << ", adaptive " << by_adaptive << "; steps: 1e-6 "
                                                   << slow.steps << ", adaptive " << adapt.steps << ", 1e-5 "
                                                   << fast.steps);
  CHECK(by_rate > 0);
  CHECK(by_adaptive <= by_rate);
  CHECK(adapt.steps < slow.steps / 3);
  double lo = 1, hi = 0;
  for (const Row& r : adapt.rows) {
    lo = std::min(lo, r.rate);
    hi = std::max(hi, r.rate);
  }
  CHECK(lo >= 1e-9);
  CHECK(hi <= 1e-5);
  CHECK(lo == 1e-9);  // at step 0, at rest
  CHECK(hi == 1e-5);  // reached
  // Never more than the factor from one row to the next (to round-off: the
  // product 1.25 x rate rounds once, by at most eps / 2, as next() rounds it).
  for (std::size_t k = 1; k < adapt.rows.size(); ++k)
    CHECK(adapt.rows[k].rate <= 1.25 * adapt.rows[k - 1].rate * (1 + eps));
}
