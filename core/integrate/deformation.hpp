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

class StrainSchedule {
 public:
  StrainSchedule() = default;
  explicit StrainSchedule(std::vector<RateSegment> segments);
  static StrainSchedule constant(double rate) { return StrainSchedule(std::vector<RateSegment>{RateSegment{rate}}); }

  double strain_at(double t) const;  // per-edge true strain after time t
  double rate_at(double t) const;
  bool empty() const { return segs_.empty(); }
  const std::vector<RateSegment>& segments() const { return segs_; }

 private:
  std::vector<RateSegment> segs_;
  std::vector<double> t_start_, eps_start_;  // where each segment begins
};

struct Deformation {
  Box reference;        // box at t_reference
  double t_reference = 0.0;
  StrainSchedule compaction;  // per-edge true strain rate
  double shear_rate_xy = 0.0, shear_rate_xz = 0.0, shear_rate_yz = 0.0;  // d(gamma)/dt, 1/tau

  // Lattice change from flips: the box in use has edge vectors
  // b' = b + u_xy a, c' = c + u_xz a + u_yz b (all the same lattice).
  int u_xy = 0, u_xz = 0, u_yz = 0;

  bool active() const {
    return !compaction.empty() || shear_rate_xy != 0 || shear_rate_xz != 0 || shear_rate_yz != 0;
  }
  // Box at time t, before any flip.
  Box box_at(double t) const;
  // Box at time t with the flips so far (the box the system uses).
  Box current_box(double t) const;
  // Flips tilts of `box` (== current_box) back within half an edge and
  // records it; true if it flipped (positions stay, contacts must be rebuilt).
  bool flip(Box& box);
  double strain_at(double t) const { return compaction.empty() ? 0.0 : compaction.strain_at(t - t_reference); }
};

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
