// The regimes where simulations go wrong quietly (issue 6, hard cases):
// compaction to phi >= 0.99, the pressure right at jamming where bond forces
// of both signs cancel, millions of periodic boundary crossings, a timestep
// beyond Verlet's stability, and the paper's claim that the bulk curve does
// not depend on the rate between 1e-5 and 1e-6.
//
// Covered elsewhere: eps_p at the edges (test_bond_plasticity.cpp), the box
// at 1e-9 per tau over 1e6 steps to round-off from the elapsed time
// (test_integrator.cpp), flat boxes and tilt flips (test_contact_list.cpp).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include "core/backend/backend.hpp"
#include "core/build/bulk_solid.hpp"
#include "core/build/fire.hpp"
#include "core/build/grain_packing.hpp"
#include "core/integrate/explosion_guard.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/measure/nonaffine.hpp"
#include "core/measure/packing_fraction.hpp"
#include "core/measure/thermo.hpp"
#include "core/state/parallel.hpp"
#include "scenes.hpp"

using namespace gp;
using namespace gp::test;

namespace {

constexpr double u_double = DBL_EPSILON / 2;  // unit round-off of double, 1.1e-16

bool all_finite(const System& s) {
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(s.particles.x[i][a]) || !std::isfinite(s.particles.v[i][a]) ||
          !std::isfinite(s.particles.f[i][a]))
        return false;
  return true;
}

// Closest non-bonded pair by brute force over all pairs (minimum image:
// valid while it is below half the box, which the tests check).
double closest_unbonded(const System& s) {
  double r2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      if (s.bonds.bonded(i, j)) continue;
      r2 = std::min(r2, norm2(s.box.minimum_image(s.particles.x[j] - s.particles.x[i])));
    }
  return std::sqrt(r2);
}

// The same from the contact list, which holds every non-bonded pair closer
// than d (checked against brute force in test_contact_list.cpp); d if none.
double closest_listed(const System& s) {
  double r2 = s.model.d * s.model.d;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t k = s.contacts.offset[i]; k < s.contacts.offset[i + 1]; ++k) {
      const ContactEntry& e = s.contacts.entries[k];
      const Vec3 shift = s.box.h_times({double(e.ix), double(e.iy), double(e.iz)});
      r2 = std::min(r2, norm2(s.particles.x[e.j] + shift - s.particles.x[i]));
    }
  return std::sqrt(r2);
}

// ------------------------------------------------------------------ phi 0.99

struct DenseRun {
  std::vector<double> pressure;  // every 100 steps, k/d
  double p_max = 0.0;            // largest pressure, k/d
  double density = 0.0;          // particles per d^3 at the end (the densest state)
  double r_min = 0.0;            // closest non-bonded pair over the whole run, d
  double phi = 0.0, phi_err = 0.0;
  std::int64_t steps = 0;
};

// Compacts 8 grains of radius 3 d (the quick start's scene) at 1e-4 per tau
// with the full model until phi >= 0.99, sampling every 100 steps.
DenseRun compact_to_dense(double eps_p) {
  System s = grain_packing(8, 3.0, 1);
  s.model.eps_p = eps_p;
  s.sort_spatially();
  Integrator integ = compaction(s, 1e-4);
  integ.setup(s);
  DenseRun out;
  out.r_min = s.model.d;
  double phi_est = 0.0;
  // the stop: phi from 2e5 points 3 standard errors above 0.99 (confirmed below with 1e6)
  const std::int64_t max_steps = 150000;  // per-edge strain 1.5: far beyond what phi 0.99 needs
  for (std::int64_t k = 1; k <= max_steps; ++k) {
    const bool sample = k % 100 == 0;
    const ForceTally t = integ.step(s, sample);
    if (!sample) continue;
    const Thermo th = measure_thermo(s, t);
    INFO("step " << k << ", P/E_eff " << th.pressure / e_eff());
    REQUIRE(std::isfinite(th.pressure));
    REQUIRE(all_finite(s));
    out.pressure.push_back(th.pressure);
    out.p_max = std::max(out.p_max, th.pressure);
    out.r_min = std::min(out.r_min, closest_listed(s));
    if (phi_est >= 0.98 || k % 1000 == 0) {
      PhiOptions po;
      po.points = phi_est >= 0.98 ? 200000 : 20000;
      po.seed = std::uint64_t(k);
      const PhiResult r = measure_phi(s, po);
      phi_est = r.phi;
      if (po.points == 200000 && r.phi - 3 * r.phi_err >= 0.99) {
        out.steps = k;
        break;
      }
    }
  }
  REQUIRE(out.steps > 0);  // phi 0.99 reached within max_steps
  out.density = double(s.size()) / s.box.volume();
  // the list misses no pair closer than d: brute force agrees at the end
  const double brute = closest_unbonded(s);
  REQUIRE(brute < 0.5 * std::min({s.box.lx, s.box.ly, s.box.lz}));
  REQUIRE(brute == Approx(closest_listed(s)).epsilon(1e-12));
  PhiOptions po;
  po.points = 1000000;
  po.seed = 99;
  const PhiResult r = measure_phi(s, po);
  out.phi = r.phi;
  out.phi_err = r.phi_err;
  return out;
}

// Overlap at which a contact carries force F: k delta + k_cubic delta^3 = F (bisection).
double overlap_for_force(const Model& m, double F) {
  double lo = 0.0, hi = m.d;
  while (m.k_contact * hi + m.k_cubic * hi * hi * hi < F) hi *= 2;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (m.k_contact * mid + m.k_cubic * mid * mid * mid < F ? lo : hi) = mid;
  }
  return hi;
}

void check_dense_run(const DenseRun& run) {
  const Model m;  // the paper's contact law: k (d - r) + 50 k/d^2 (d - r)^3
  const double Ee = e_eff();
  INFO("steps " << run.steps << ", phi " << run.phi << " +- " << run.phi_err << ", P_max/E_eff " << run.p_max / Ee
                << ", density " << run.density << ", closest non-bonded pair " << run.r_min << " d");
  // phi from 1e6 points (standard error 1e-4): the stop used 2e5 points and 3 errors of margin
  CHECK(run.phi >= 0.99);

  // Monotone pressure. Below P/E_eff = 1e-4 the grains are still colliding
  // (kinetic energy up to 5e-3 k d^2) and P, mostly from collisions,
  // fluctuates by its own size: only finiteness is claimed there. Past it:
  //  - between samples 100 steps apart P may drop by a rearrangement of a
  //    grain, which releases about its share of the load, 1/8 of P with 8
  //    grains; allowing two grains at once, P_next >= (1 - 2/8) P_prev
  //    (measured: at most 14%, at P/E_eff ~ 3e-4 just past jamming);
  //  - over 1000 steps (per-edge strain 0.01) the compaction adds more than
  //    any rearrangement releases: P never lower than 1000 steps before
  //    (measured: at least +6% for eps_p = 1, +1.6% for eps_p = 0.01 in its
  //    plastic plateau).
  const std::vector<double>& P = run.pressure;
  for (std::size_t k = 0; k + 1 < P.size(); ++k) {
    if (P[k] / Ee <= 1e-4) continue;
    INFO("sample " << k << " (step " << 100 * (k + 1) << "), P/E_eff " << P[k] / Ee);
    CHECK(P[k + 1] >= 0.75 * P[k]);
    if (k + 10 < P.size()) CHECK(P[k + 10] >= P[k]);
  }
  CHECK(run.p_max / Ee > 1e-2);  // the test did reach the dense, stiff regime

  // The closest non-bonded pair. At pressure P a particle carries across any
  // plane the force P rho^(-2/3) (its share of the area, rho the number
  // density); the largest contact force in a jammed force network is a few
  // times the mean (exponential tail: max/mean ~ ln(contacts) ~ 10 for 2e4
  // contacts), so no contact carries more than F = 10 P_max rho^(-2/3)
  // (measured: the closest pair carries 1.75 and 2.2 times P rho^(-2/3) for
  // eps_p = 1 and 0.01). The overlap it takes to
  // carry F is delta(F), from k delta + 50 k delta^3 = F; without the cubic
  // term delta = F/k would exceed d here and nothing would stop particles
  // passing through each other.
  const double F = 10.0 * run.p_max * std::pow(run.density, -2.0 / 3.0);
  const double r_bound = m.d - overlap_for_force(m, F);
  INFO("bound from the cubic term: r >= " << r_bound << " d (F = " << F << " k d)");
  CHECK(r_bound > 0.0);
  CHECK(F / m.k_contact > m.d);  // the harmonic term alone would allow r <= 0
  CHECK(run.r_min >= r_bound);
}

}  // namespace

TEST_CASE(
    "Elastic grains compacted to phi 0.99 keep a finite rising pressure and the cubic term keeps unbonded particles "
    "apart",
    "[hard][long]") {
  check_dense_run(compact_to_dense(1.0));
}

TEST_CASE(
    "Soft plastic grains eps_p 0.01 compacted to phi 0.99 keep a finite rising pressure and the cubic term keeps "
    "unbonded particles apart",
    "[hard][long]") {
  check_dense_run(compact_to_dense(0.01));
}

// ------------------------------------------------------- pressure at jamming

namespace {

// A bonded solid in mechanical equilibrium whose bonds carry self-stress of
// both signs (built lengths r0 scattered by +-2% about the lattice's, then
// relaxed with FIRE), at rest (v = 0: no kinetic or damping part).
System self_stressed_solid(std::uint64_t seed) {
  System s = jiggled_fcc(5, 1.0, 0.2, 1.5, seed);  // 500 particles, 18 bonds each
  std::vector<BondPair> pairs = s.bonds.pairs();
  std::mt19937_64 g(seed + 1);
  for (BondPair& b : pairs) b.r0 *= 1.0 + 0.04 * (uniform(g) - 0.5);
  s.bonds = Bonds::from_pairs(s.size(), pairs);
  s.forces_current = false;
  // FIRE's steps reach 0.5 tau, beyond the pair damping's stability (0.18
  // tau, see the guard): minimise without it (a minimiser needs no friction)
  s.effects.damping = false;
  FireOptions fo;
  fo.f_tol = 1e-10;
  fire_minimise(s, fo);
  s.effects.damping = true;
  REQUIRE(all_finite(s));
  return s;
}

// Pressure of the code: virial of one force call (block sums, compensated
// over blocks) plus the kinetic tensor, over V.
double code_pressure(System& s) {
  refresh_contacts(s);
  return measure_thermo(s, compute_forces(s, true)).pressure;
}

// Scales the box and positions about the centre by (1 + e) per edge.
void scale(System& s, double e) {
  const double strain[6] = {e, e, e, 0, 0, 0};
  apply_strain(s, strain);
}

struct Reference {
  long double pressure = 0;  // k/d
  long double bound = 0;     // round-off bound of the code's pressure, k/d
  long double absolute = 0;  // sum over pairs of |r . f| / 3V: the size of what cancels, k/d
};

// The pressure again, pair by pair in long double (64-bit significand,
// u = 5.4e-20) from the same double positions: bonds k (r - r_eq), contacts
// k (d - r) + k_cubic (d - r)^3 by brute force over all non-bonded pairs.
// And the bound on the code's error in double (u = 1.1e-16):
//  - each pair term r . f = F r is computed from positions through ~10
//    roundings (difference, image, squares, sqrt, r - r_eq, force, F/r, its
//    products with the components), each at most u times k r^2 (r's error
//    times the stiffness times r) or |F r|: 10 u (k r^2 + |F r|) per pair;
//  - a block's sum of m terms in plain double is off by at most (m - 1) u
//    times the sum of their magnitudes (Higham, gamma_{m-1}), per component;
//    the magnitudes of the xx, yy, zz parts of a pair add up to |F r|;
//  - the compensated sum over blocks, the trace and the divisions add a few
//    u of the components' sizes.
Reference reference_pressure(const System& s) {
  using LD = long double;
  const LD u = LD(u_double);
  const Box& box = s.box;
  const Model& m = s.model;
  LD w = 0, abs_sum = 0, eval_err = 0;
  auto image = [&](LD d, double L) { return d - LD(L) * std::nearbyint(d / LD(L)); };
  auto add = [&](LD Fr, LD r) {  // Fr: r . f, positive repulsive
    w += Fr;
    abs_sum += std::fabs(Fr);
    eval_err += 10 * u * (LD(m.k) * r * r + std::fabs(Fr));
  };
  REQUIRE(box.orthogonal());
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const LD dx = image(LD(s.particles.x[j].x) - LD(s.particles.x[i].x), box.lx);
      const LD dy = image(LD(s.particles.x[j].y) - LD(s.particles.x[i].y), box.ly);
      const LD dz = image(LD(s.particles.x[j].z) - LD(s.particles.x[i].z), box.lz);
      const LD r = std::sqrt(dx * dx + dy * dy + dz * dz);
      const std::size_t k = std::size_t(std::find(s.bonds.partner.begin() + s.bonds.row_begin(i),
                                                  s.bonds.partner.begin() + s.bonds.row_end(i), std::uint32_t(j)) -
                                        s.bonds.partner.begin());
      if (k < s.bonds.row_end(i)) {
        const LD r_eq = (1 + LD(s.bonds.e_p[k])) * LD(s.bonds.r0[k]);
        add(-LD(m.k) * (r - r_eq) * r, r);  // attractive k (r - r_eq) > 0 lowers the pressure
      } else if (r < LD(m.d)) {
        const LD delta = LD(m.d) - r;
        add((LD(m.k_contact) * delta + LD(m.k_cubic) * delta * delta * delta) * r, r);
      }
    }
  // entries per block of the code's reduction: bond rows and contact rows
  std::size_t m_max = 0;
  for (std::size_t b0 = 0; b0 < n; b0 += force_block_size) {
    const std::size_t b1 = std::min(n, b0 + force_block_size);
    std::size_t entries = s.bonds.offset[b1] - s.bonds.offset[b0];
    if (s.contacts.valid()) entries += s.contacts.offset[b1] - s.contacts.offset[b0];
    m_max = std::max(m_max, entries);
  }
  const LD V = LD(box.lx) * LD(box.ly) * LD(box.lz);
  Reference out;
  out.pressure = w / (3 * V);
  out.absolute = abs_sum / (3 * V);
  out.bound = (eval_err + LD(m_max) * u * abs_sum + 8 * u * abs_sum) / (3 * V) + 4 * u * std::fabs(out.pressure);
  return out;
}

// Brings the pressure of `s` to about `target` (k/d) by scaling the box: P is
// smooth in the scale, so a few secant steps on P(e) do it.
void tune_pressure(System& s, double target) {
  double e0 = 0.0, p0 = code_pressure(s);
  double e1 = 1e-6;
  scale(s, e1);
  double p1 = code_pressure(s);
  for (int it = 0; it < 8 && std::abs(p1 - target) > 0.1 * std::abs(target); ++it) {
    const double e2 = e1 + (target - p1) * (e1 - e0) / (p1 - p0);
    scale(s, (1 + e2) / (1 + e1) - 1);
    e0 = e1;
    p0 = p1;
    e1 = e2;
    p1 = code_pressure(s);
  }
}

}  // namespace

TEST_CASE("Right at jamming the pressure is summed to round-off although bond forces of both signs cancel", "[hard]") {
  System s = self_stressed_solid(11);
  const double Ee = e_eff();
  for (const double target : {1e-7, 1e-9}) {
    INFO("target P/E_eff " << target);
    tune_pressure(s, target * Ee);
    const double p = code_pressure(s);
    const Reference ref = reference_pressure(s);
    INFO("P/E_eff: code " << p / Ee << ", long double " << double(ref.pressure) / Ee << "; |difference| "
                          << double(std::fabs(p - ref.pressure)) << " k/d, round-off bound " << double(ref.bound)
                          << " k/d; the pair terms add up to " << double(ref.absolute) << " k/d in magnitude");
    // the state is the hard case: P within a factor 3 of the target, its
    // pair terms cancelling by more than 5 orders of magnitude
    const double ratio = double(ref.pressure) / (target * Ee);
    REQUIRE(ratio > 1.0 / 3);
    REQUIRE(ratio < 3.0);
    REQUIRE(ref.absolute > 1e5 * std::fabs(ref.pressure));
    // the code's pressure is the exact one to within its round-off bound...
    CHECK(std::fabs(p - ref.pressure) <= ref.bound);
    // ...and that bound is negligible against P itself, even at 1e-9 E_eff
    CHECK(ref.bound < 1e-3 * std::fabs(ref.pressure));
  }
}

// ------------------------------------------------------ boundary crossings

namespace {

// Eight particles in lanes along the edge a of a small periodic cell (edges
// of 4 d): four lanes at the half-lattice offsets in the (b, c) plane, two
// particles per lane 2 d apart along a. Each lane moves along a at its own
// speed, and everything drifts with a common velocity: lanes pass each other
// 2 d or more apart, particles of a lane keep their spacing, so no pair ever
// comes within d + skin and every particle flies freely, x(t) = x0 + v t.
System lanes(const Box& box) {
  System s;
  s.box = box;
  s.effects.contacts = true;                             // the contact list's rebuilds are what wrap positions
  const double lane_speed[4] = {9.7, -13.1, 7.3, 21.9};  // along a, d/tau
  const Vec3 common{0.0, -6.1, 3.3};
  const Vec3 a_hat = (1.0 / norm(box.a())) * box.a();
  std::int64_t id = 1;
  for (int lane = 0; lane < 4; ++lane)
    for (int q = 0; q < 2; ++q) {
      const Vec3 frac{0.125 + 0.5 * q, 0.125 + 0.5 * (lane & 1), 0.125 + 0.5 * (lane >> 1)};
      s.particles.add(id++, box.to_cartesian(frac));
      s.particles.v.back() = common + lane_speed[lane] * a_hat;
    }
  return s;
}

struct Crossings {
  std::uint64_t crossings = 0;    // sum over particles of |image change| per axis
  long double worst_wrapped = 0;  // largest |(unwrapped - x0) - v t| from image flags, in long double, d
  long double bound_wrapped = 0;  // its round-off bound, d
  double worst_unwrap_api = 0;    // the same through Box::unwrap in double, d
  double bound_unwrap_api = 0;
  double worst_nonaffine = 0;  // |nonaffine - v t|, d
  double bound_nonaffine = 0;
  double outside = 0;  // how far a wrapped fractional coordinate left [0, 1)
};

Crossings fly(const Box& box, std::int64_t steps) {
  System s = lanes(box);
  const std::vector<Vec3> x0 = s.particles.x;
  const std::vector<std::array<int, 3>> im0 = s.particles.image;
  start_nonaffine_tracking(s);
  Integrator integ;
  integ.dt = 0.1;
  Crossings c;
  for (std::int64_t k = 0; k < steps; ++k) {
    integ.step(s, false);
    // wrapped after every step: each step moves a particle by more than
    // half the skin, so the list is rebuilt (and positions wrapped) each step
    for (const Vec3& x : s.particles.x) {
      const Vec3 f = s.box.to_fractional(x);
      for (int a = 0; a < 3; ++a) c.outside = std::max({c.outside, -f[a], f[a] - 1.0});
    }
  }
  REQUIRE(s.contacts.builds >= std::uint64_t(steps));
  // Round-off. Each step adds fl(dt v) to a coordinate of size below X
  // (the cell's extent from the origin plus one step of at most 2.2 d): one
  // rounding, u X; a rebuild may subtract an edge vector h n (n in {-1, 0, 1}
  // per axis: a step is shorter than an edge), up to three more: 3 u X; and
  // fl(dt v) itself is off by u |dt v|, the same every step. Over K steps:
  // K u (4 X + |dt v|) per coordinate, against K dt v in long double.
  const double X = std::max({std::abs(box.lo.x) + box.lx + std::abs(box.xy) + std::abs(box.xz),
                             std::abs(box.lo.y) + box.ly + std::abs(box.yz), std::abs(box.lo.z) + box.lz}) +
                   3.0;
  using LD = long double;
  const LD K = LD(steps);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3& v = s.particles.v[i];
    const Vec3 unwrapped = s.box.unwrap(s.particles.x[i], s.particles.image[i]);
    const Vec3 start = s.box.unwrap(x0[i], im0[i]);
    LD period[3];
    for (int a = 0; a < 3; ++a) {
      c.crossings += std::uint64_t(std::abs(s.particles.image[i][a] - im0[i][a]));
      period[a] = LD(s.particles.image[i][a] - im0[i][a]);
    }
    // unwrapped - x0 = (x - x0) + h (image - image0), exactly in long double
    const LD h_n[3] = {LD(box.lx) * period[0] + LD(box.xy) * period[1] + LD(box.xz) * period[2],
                       LD(box.ly) * period[1] + LD(box.yz) * period[2], LD(box.lz) * period[2]};
    for (int a = 0; a < 3; ++a) {
      const LD exact = K * LD(integ.dt) * LD(v[a]);
      const LD moved = (LD(s.particles.x[i][a]) - LD(x0[i][a])) + h_n[a];
      c.worst_wrapped = std::max(c.worst_wrapped, std::fabs(moved - exact));
      c.bound_wrapped = std::max(c.bound_wrapped, K * LD(u_double) * (4 * LD(X) + std::fabs(LD(integ.dt) * LD(v[a]))));
      // Box::unwrap adds h image in double (products by the image counts,
      // their sum, the sum with x: three roundings of at most u |unwrapped|
      // each), at both ends
      c.worst_unwrap_api = std::max(c.worst_unwrap_api, double(std::fabs(LD(unwrapped[a] - start[a]) - exact)));
      c.bound_unwrap_api = std::max(
          c.bound_unwrap_api, double(c.bound_wrapped) + 3 * u_double * (std::abs(unwrapped[a]) + std::abs(start[a])) +
                                  u_double * std::abs(unwrapped[a] - start[a]));
      // the non-affine integral adds fl(dt v) to a running sum that grows to
      // |dt v| K: step k rounds at most u |dt v| k, K^2 u |dt v| / 2 in all
      c.worst_nonaffine = std::max(c.worst_nonaffine, double(std::fabs(LD(s.nonaffine[i][a]) - exact)));
      c.bound_nonaffine =
          std::max(c.bound_nonaffine, double(K * (K + 1) / 2 * LD(u_double) * std::fabs(LD(integ.dt) * LD(v[a]))) +
                                          double(K) * u_double * std::abs(integ.dt * v[a]));
    }
  }
  return c;
}

void check_crossings(const Crossings& c) {
  INFO("crossings " << c.crossings << "; |displacement - v t|: image flags " << double(c.worst_wrapped) << " (bound "
                    << double(c.bound_wrapped) << "), Box::unwrap " << c.worst_unwrap_api << " (bound "
                    << c.bound_unwrap_api << "), non-affine sum " << c.worst_nonaffine << " (bound "
                    << c.bound_nonaffine << "); outside the cell by " << c.outside);
  CHECK(c.crossings > 1000000);
  // A wrapped point stays in [0, 1): the wrap subtracts whole edges, and a
  // point that rounds onto a face is left there (ulp of a fraction below 1: 1.1e-16)
  CHECK(c.outside <= 2 * u_double);
  CHECK(c.worst_wrapped <= c.bound_wrapped);
  CHECK(c.worst_unwrap_api <= c.bound_unwrap_api);
  CHECK(c.worst_nonaffine <= c.bound_nonaffine);
}

}  // namespace

TEST_CASE(
    "Millions of boundary crossings leave positions wrapped and displacements equal to v t to round-off - orthogonal "
    "box",
    "[hard]") {
  // 8 particles crossing ~4 faces per step together: 3e5 steps for > 1e6 crossings
  check_crossings(fly(Box::cube(4.0), 300000));
}

TEST_CASE(
    "Millions of boundary crossings leave positions wrapped and displacements equal to v t to round-off - tilted box",
    "[hard]") {
  Box box = Box::cube(4.0);
  box.lo = {-2.0, -2.0, -2.0};
  box.xy = 1.3;
  box.xz = -0.7;
  box.yz = 0.6;  // within half an edge: no flips
  check_crossings(fly(box, 300000));
}

// ------------------------------------------------------- the explosion guard

namespace {

// Simple cubic lattice, spacing d, bonded within 1.5 d: 6 axial and 12
// face-diagonal bonds per particle, the paper's effects.
System bonded_cubic(int n) {
  System s = cubic_lattice(n, 1.0);
  bond_all_within(s, 1.5);
  s.effects = Effects::paper();
  return s;
}

// Steps until the guard fires (0: it did not within `steps`).
std::int64_t steps_to_instability(System s, double dt, std::int64_t steps, Instability* found) {
  const ExplosionGuard guard(s);
  random_velocities(s, 1e-4, 5);  // thermal noise of 1e-4 d/tau
  Integrator integ;
  integ.dt = dt;
  for (std::int64_t k = 1; k <= steps; ++k) {
    integ.step(s, false);
    // the speeds the step's last kick measured, and the guard's own pass
    // over the velocities (an integrator without that record), judge alike
    Integrator unrecorded = integ;
    unrecorded.end_speed = {};
    REQUIRE(guard.check(s, integ) == guard.check(s, unrecorded));
    if (!guard.check(s, integ, found)) {
      REQUIRE(all_finite(s));  // caught before anything became NaN
      return k;
    }
  }
  return 0;
}

}  // namespace

TEST_CASE("The guard knows velocity Verlet's stability limit of a bonded lattice with pair damping", "[hard][guard]") {
  // The lattice's stiffest mode: wave vector (pi/d, 0, 0), polarised along
  // x: the 2 axial bonds give 2 (1 - cos pi) = 4, the 8 face diagonals with
  // an x component 8 (1 - cos pi) (1/2) = 8: mu_max = 12. With k = Gamma =
  // m = 1, (omega dt)^2 + 2 c dt < 4 gives 12 (dt^2 + 2 dt) < 4, dt < -1 +
  // sqrt(4/3) = 0.1547 tau; without damping 2/sqrt(12) = 0.5774 tau.
  const System s = bonded_cubic(6);
  const ExplosionGuard guard(s);
  // power iteration approaches mu_max from below: 60 iterations within 0.1%
  CHECK(guard.mu_max() == Approx(12.0).epsilon(1e-3));
  CHECK(guard.mu_max() <= 12.0 * (1 + 1e-12));
  const double limit = -1.0 + std::sqrt(4.0 / 3.0);
  CHECK(guard.dt_limit() == Approx(limit).epsilon(1e-3));
  System undamped = s;
  undamped.effects.damping = false;
  CHECK(ExplosionGuard(undamped).dt_limit() == Approx(2.0 / std::sqrt(12.0)).epsilon(1e-3));
  // the paper's dt = 0.1 is inside the limit of this lattice
  CHECK(0.1 < guard.dt_limit());

  Instability found;
  SECTION("5% below the limit the run is stable for 2e4 steps and the guard stays quiet") {
    CHECK(steps_to_instability(s, 0.95 * limit, 20000, &found) == 0);
  }
  SECTION("20% above it the fastest mode grows by 1.47 per step and the guard stops the run naming the timestep") {
    // the mode's eigenvalue at dt = 1.2 x 0.1547: lambda^2 + 0.64 lambda -
    // 1.23 = 0, |lambda| = 1.47; from noise of 1e-4 d/tau (1.9e-5 d per
    // step) to 0.1 d takes ln(5e3)/ln(1.47) = 22 steps if the noise were all
    // in that mode; its share of random noise, 1/sqrt(3N), costs another
    // ln(sqrt(648))/ln(1.47) = 8. Bound: 60 steps, twice that.
    const std::int64_t k = steps_to_instability(s, 1.2 * limit, 20000, &found);
    INFO(found.message());
    CHECK(k > 0);
    CHECK(k <= 60);
    CHECK(found.cause == "timestep too large");
    CHECK(found.message().find("timestep too large") != std::string::npos);
    CHECK(found.step == k);
  }
}

TEST_CASE("A run with the guard inside stops at the step and with the diagnosis of the guard checked after every step",
          "[hard][guard]") {
  // Integrator::run fuses the end of a step with the start of the next only
  // when the guard will find the step sound (from the force call's preview
  // of the kick); the step it objects to ends unfused and is judged on its
  // own state.
  const System s = bonded_cubic(6);
  const double dt = 1.2 * (-1.0 + std::sqrt(4.0 / 3.0));  // 20% above the lattice's limit (test above)
  Instability found;
  const std::int64_t k = steps_to_instability(s, dt, 20000, &found);
  REQUIRE(k > 0);
  System r = s;
  const ExplosionGuard guard(r);
  random_velocities(r, 1e-4, 5);  // as steps_to_instability does
  Integrator integ;
  integ.dt = dt;
  std::optional<Instability> caught;
  try {
    integ.run(r, 20000, &guard);
  } catch (const InstabilityError& e) {
    caught = e.info();
  }
  REQUIRE(caught.has_value());
  CHECK(caught->step == k);
  CHECK(r.step == k);
  CHECK(caught->particle_id == found.particle_id);
  CHECK(caught->displacement == found.displacement);
  CHECK(caught->message() == found.message());
}

TEST_CASE("A velocity made NaN by a NaN force is caught from the step's own kick as by a pass over the velocities",
          "[hard][guard]") {
  System s = bonded_cubic(4);
  const ExplosionGuard guard(s);
  Integrator integ;
  integ.step(s, false);
  REQUIRE(guard.check(s, integ));
  s.particles.f[5].y = std::numeric_limits<double>::quiet_NaN();  // as a broken force call would leave it
  integ.step(s, false);  // the first half kick, then the second, carry it into v
  Integrator unrecorded = integ;
  unrecorded.end_speed = {};
  CHECK(integ.end_speed.non_finite);
  Instability found;
  CHECK_FALSE(guard.check(s, integ, &found));
  CHECK_FALSE(guard.check(s, unrecorded));
  CHECK(found.non_finite);
}

TEST_CASE("The guard blames the compaction when it rams unbonded particles into stiff overlaps at a sound timestep",
          "[hard][guard]") {
  // Compacting the lattice at 0.03 per tau (300 times the quick start's
  // rate): at a per-edge strain of ~0.9 (spacing 0.41 d) the unbonded
  // body-diagonal neighbours, built sqrt(3) d apart, are 0.71 d apart, and
  // the cubic term has made their contacts 1 + 150 (0.29)^2 = 14 k stiff;
  // there the run goes unstable (measured: step 300), and the guard reports
  // the deepest overlap of the state it stops (0.52 d, a 42 k contact).
  System s = bonded_cubic(4);
  random_velocities(s, 1e-3, 9);
  const ExplosionGuard guard(s);
  Integrator integ = compaction(s, 0.03);
  Instability found;
  std::int64_t k = 1;
  for (; k <= 2000; ++k) {
    integ.step(s, false);
    if (!guard.check(s, integ, &found)) break;
  }
  INFO(found.message());
  REQUIRE(k <= 2000);
  REQUIRE(all_finite(s));
  CHECK(found.cause == "strain rate too fast or compaction too far");
  CHECK(found.rate == 0.03);
  // the reported overlap is the deepest one of the state (brute force)
  CHECK(found.max_overlap == Approx(s.model.d - closest_unbonded(s)).epsilon(1e-12));
  CHECK(found.max_overlap > 0.25);
  CHECK(found.contact_stiffness == Approx(1 + 150 * found.max_overlap * found.max_overlap).epsilon(1e-12));
}

// --------------------------------------------- rate dependence of the bulk curve

namespace {

constexpr double K_paper = 1.24;  // k/d, the grain material's bulk modulus (paper, Sec. 3.1)
constexpr int bulk_points = 6;    // true volumetric strains 0.05, 0.10, ..., 0.30

struct BulkCurve {
  double p_over_k[bulk_points];  // P/K at 3 eps = 0.05 (k + 1)
  double frac_plastic[bulk_points];
};

// The paper's appendix scene at a size one core runs at 1e-6 in about a
// minute: an amorphous bonded solid of side 6 d (266 particles; the paper:
// 50 d), compacted at a per-edge true strain rate `rate` to a true
// volumetric strain 3 eps = 0.3, P sampled at the steps where 3 eps crosses
// 0.05, 0.10, ...
BulkCurve bulk_curve(double eps_p, double rate, std::uint64_t seed) {
  System s = bulk_solid(6.0, seed);
  s.model.eps_p = eps_p;
  s.sort_spatially();
  Integrator integ = compaction(s, rate);
  integ.setup(s);
  BulkCurve c{};
  int next = 0;
  while (next < bulk_points) {
    const double target = 0.05 * (next + 1);
    const bool want = 3.0 * integ.deformation.strain_at(s.time + integ.dt) >= target * (1 - 1e-12);
    const ForceTally t = integ.step(s, want);
    if (!want) continue;
    const Thermo th = measure_thermo(s, t);
    REQUIRE(std::isfinite(th.pressure));
    c.p_over_k[next] = th.pressure / K_paper;
    c.frac_plastic[next] = th.frac_plastic;
    ++next;
  }
  return c;
}

double rms_difference(const BulkCurve& a, const BulkCurve& b) {
  double s = 0;
  for (int k = 0; k < bulk_points; ++k) s += (a.p_over_k[k] - b.p_over_k[k]) * (a.p_over_k[k] - b.p_over_k[k]);
  return std::sqrt(s / bulk_points);
}

// "Virtually no difference" between the rates, made a number: the rate
// changes P/K by less than half of what changes it between two samples of
// the same size (another seed), RMS over the six strains. A compaction that
// is not quasi-static fails it: at this size and eps_p = 0.05, 1e-4 against
// 1e-5 differs by about the sample scatter (1.7% of P at 3 eps = 0.3), 1e-3
// by five times it.
void check_rate_independent(double eps_p, BulkCurve* slow_out) {
  const BulkCurve fast = bulk_curve(eps_p, 1e-5, 1);
  const BulkCurve slow = bulk_curve(eps_p, 1e-6, 1);
  const BulkCurve other = bulk_curve(eps_p, 1e-5, 2);
  const double by_rate = rms_difference(fast, slow), by_sample = rms_difference(fast, other);
  for (int k = 0; k < bulk_points; ++k)
    UNSCOPED_INFO("3 eps " << 0.05 * (k + 1) << ": P/K at 1e-5 " << fast.p_over_k[k] << ", at 1e-6 " << slow.p_over_k[k]
                           << ", seed 2 at 1e-5 " << other.p_over_k[k] << "; plastic fraction "
                           << slow.frac_plastic[k]);
  INFO("RMS difference of P/K: between the rates " << by_rate << ", between samples " << by_sample);
  CHECK(by_sample > 0);
  CHECK(by_rate < 0.5 * by_sample);
  *slow_out = slow;
}

}  // namespace

TEST_CASE(
    "Bulk solid - elastic bonds: rates 1e-5 and 1e-6 give virtually the same curve and P = K 3 eps steepening by about "
    "10% at 0.3",
    "[hard][long]") {
  BulkCurve c{};
  check_rate_independent(1.0, &c);
  for (int k = 0; k < bulk_points; ++k) CHECK(c.frac_plastic[k] == 0.0);
  // Linear elasticity at 3 eps = 0.05: P/K = 3 eps to within the sample's
  // own K (K of a 266-particle sample scatters by ~2% between seeds; K_P of
  // a 20 d solid is 1.25 against the paper's 1.24) and the ~1% the curve has
  // steepened by then: 5%.
  CHECK(c.p_over_k[0] == Approx(0.05).epsilon(0.05));
  // At 0.3 the paper sees the pressure "visibly exceed the initial linear
  // extrapolation ... an approximately 10% increase in the slope": above
  // 3 eps, by less than 20%.
  CHECK(c.p_over_k[5] > 0.30);
  CHECK(c.p_over_k[5] < 1.2 * 0.30);
}

TEST_CASE(
    "Bulk solid - eps_p 0.05: rates 1e-5 and 1e-6 give virtually the same curve - elastic up to yield then a near "
    "plateau",
    "[hard][long]") {
  BulkCurve c{};
  check_rate_independent(0.05, &c);
  // below yield (no bond has moved its e_p at 3 eps = 0.05) the elastic
  // curve, to the same 5%; past it the paper's near plateau: from 0.15 to
  // 0.30 P changes by less than a fifth of what the elastic solid gains
  // there (0.15 K against its 0.16 K, from the 10%-steeper line)
  CHECK(c.frac_plastic[0] == 0.0);
  CHECK(c.p_over_k[0] == Approx(0.05).epsilon(0.05));
  CHECK(c.frac_plastic[5] > 0.1);
  CHECK(std::abs(c.p_over_k[5] - c.p_over_k[2]) < 0.2 * 0.15);
}
