#pragma once
// Box deformation, an updater driven by a schedule of true strain rates.
//
// Isotropic compaction: every edge follows L(t) = L(0) exp(-eps(t)) with
// eps(t) the per-edge true strain, the integral of the rate schedule,
// evaluated from the elapsed time (never by multiplying a factor every step,
// which would lose the strain to rounding at rates of 1e-9). The volumetric
// strain is 3 eps. Shear: the tilt factor xy (and xz, yz) follows an
// engineering shear strain gamma(t) = gamma_rate t times the current edge.
// The box changes about its centre; positions are remapped affinely at the
// end of each step (after the second half-kick, as LAMMPS's
// `fix deform ... remap x`); velocities are left alone.
#include <limits>
#include <vector>

#include "core/state/box.hpp"

namespace gp {

struct System;

// A piece of the rate schedule: `rate` (1/tau, positive compresses) until the
// per-edge true strain reaches `until_strain`.
struct RateSegment {
  double rate;
  double until_strain = std::numeric_limits<double>::infinity();
};

// A rate chosen from the state at each row (the campaign's `adaptive`
// segment): the inertial number I = rate d sqrt(rho / P) (GDR MiDi 2004, da
// Cruz et al. 2005; small I: quasi-static) is held at or below its target,
// within [rate_min, rate_max]. d is the particle diameter (Model::d) and rho
// the mass density of the box (mass_density); for grains of radius R the
// grain-scale I is (2R/d) times this one. Near zero or negative pressure the
// criterion asks for no particular rate and the rate sits at rate_min.
//
// Smoothing: from one row to the next the rate changes by at most the factor
// max_factor (up or down). A homogeneous change of rate in a periodic box
// launches no wave from any boundary; what it excites is a homogeneous
// transient of the dynamic part of the stress, which is proportional to the
// rate (viscous and inertial terms), so a change by a factor f excites at most
// (f - 1) times the dynamic stress already present, and the I target keeps
// that small. A first-order relaxation toward the target would need a time
// constant and a second piece of state; the factor needs neither: the current
// rate (the schedule's last segment) is all the state there is.
struct AdaptiveRate {
  double inertial_number = 1e-4;  // target I, dimensionless
  double rate_min = 1e-9;         // 1/tau
  double rate_max = 1e-4;         // 1/tau
  double max_factor = 1.25;       // largest change of the rate from one row to the next, > 1

  // The rate that gives I = inertial_number, clamped to the bounds: pressure
  // in k/d, density in m/d^3, d in d; rate_min where pressure <= 0.
  double target(double pressure, double density, double d) const;
  // The rate for the steps after a row: the target, changed from `current`
  // by at most max_factor, within the bounds.
  double next(double current, double pressure, double density, double d) const;
};

class StrainSchedule {
 public:
  StrainSchedule() = default;
  explicit StrainSchedule(std::vector<RateSegment> segments);
  static StrainSchedule constant(double rate) { return StrainSchedule(std::vector<RateSegment>{RateSegment{rate}}); }

  double strain_at(double t) const;  // per-edge true strain after time t
  double rate_at(double t) const;
  // Ends the open last segment at time t (>= its start, and with no
  // until_strain) and continues at `rate` from there; nothing changes when
  // `rate` is the last segment's rate. The adaptive rate changes by this,
  // at rows only, so the schedule is a function of the states at rows.
  void change_rate(double t, double rate);
  bool empty() const { return segs_.empty(); }
  const std::vector<RateSegment>& segments() const { return segs_; }

 private:
  std::vector<RateSegment> segs_;
  std::vector<double> t_start_, eps_start_;  // where each segment begins
};

struct Deformation {
  Box reference;  // box at t_reference
  double t_reference = 0.0;
  StrainSchedule compaction;                                             // per-edge true strain rate
  double shear_rate_xy = 0.0, shear_rate_xz = 0.0, shear_rate_yz = 0.0;  // d(gamma)/dt, 1/tau

  // Lattice change from flips: the box in use has edge vectors
  // b' = b + u_xy a, c' = c + u_xz a + u_yz b (all the same lattice).
  int u_xy = 0, u_xz = 0, u_yz = 0;

  bool active() const { return !compaction.empty() || shear_rate_xy != 0 || shear_rate_xz != 0 || shear_rate_yz != 0; }
  // Box at time t, before any flip.
  Box box_at(double t) const;
  // Box at time t with the flips so far (the box the system uses).
  Box current_box(double t) const;
  // Flips tilts of `box` (== current_box) back within half an edge and
  // records it; true if it flipped (positions stay, contacts must be rebuilt).
  bool flip(Box& box);
  double strain_at(double t) const { return compaction.empty() ? 0.0 : compaction.strain_at(t - t_reference); }
  double rate_at(double t) const { return compaction.empty() ? 0.0 : compaction.rate_at(t - t_reference); }
  // StrainSchedule::change_rate at the system's time t.
  void change_rate(double t, double rate) { compaction.change_rate(t - t_reference, rate); }
};

// Mass density of the box: total particle mass over its volume, m/d^3.
double mass_density(const System& s);

// Maps positions affinely from box `from` to box `to` (same fractional coordinates).
void remap_affine(System& s, const Box& from, const Box& to);

// The map of remap_affine between two orthogonal boxes, x -> c' + (L'/L)(x - c),
// for the loop that runs it together with other passes (Integrator::run).
struct OrthogonalRemap {
  Vec3 c0, c1;
  double fx, fy, fz;
  OrthogonalRemap(const Box& from, const Box& to)
      : c0(from.centre()), c1(to.centre()), fx(to.lx / from.lx), fy(to.ly / from.ly), fz(to.lz / from.lz) {}
  Vec3 operator()(const Vec3& x) const {
    return {c1.x + fx * (x.x - c0.x), c1.y + fy * (x.y - c0.y), c1.z + fz * (x.z - c0.z)};
  }
};

// Applies a small prescribed strain at once (step-wise mode): the box and
// positions are mapped by x -> c + (I + strain)(x - c), strain upper triangular
// in LAMMPS's box convention (xx, yy, zz, xy, xz, yz). The contact list is
// invalidated.
void apply_strain(System& s, const double strain[6]);

}  // namespace gp
