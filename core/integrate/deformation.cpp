#include "core/integrate/deformation.hpp"
#include "core/state/parallel.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/system/system.hpp"

namespace gp {

StrainSchedule::StrainSchedule(std::vector<RateSegment> segments) : segs_(std::move(segments)) {
  double t = 0.0, eps = 0.0;
  for (std::size_t k = 0; k < segs_.size(); ++k) {
    const RateSegment& s = segs_[k];
    if (!std::isfinite(s.rate)) throw std::invalid_argument("strain rate must be finite");
    t_start_.push_back(t);
    eps_start_.push_back(eps);
    if (k + 1 < segs_.size()) {
      if (!std::isfinite(s.until_strain) || s.rate == 0.0 || (s.until_strain - eps) / s.rate < 0.0)
        throw std::invalid_argument("rate segment " + std::to_string(k) + " never reaches its until_strain");
      t += (s.until_strain - eps) / s.rate;
      eps = s.until_strain;
    }
  }
}

double StrainSchedule::strain_at(double t) const {
  if (segs_.empty()) return 0.0;
  std::size_t k = segs_.size() - 1;
  while (k > 0 && t < t_start_[k]) --k;
  return eps_start_[k] + segs_[k].rate * (t - t_start_[k]);
}

double StrainSchedule::rate_at(double t) const {
  if (segs_.empty()) return 0.0;
  std::size_t k = segs_.size() - 1;
  while (k > 0 && t < t_start_[k]) --k;
  return segs_[k].rate;
}

void StrainSchedule::change_rate(double t, double rate) {
  if (segs_.empty() || std::isfinite(segs_.back().until_strain))
    throw std::logic_error("change_rate: the schedule has no open last segment");
  if (!(rate > 0.0) || !std::isfinite(rate))
    throw std::invalid_argument("change_rate: the rate must be positive and finite");
  if (rate == segs_.back().rate) return;
  std::vector<RateSegment> segs = segs_;
  if (t <= t_start_.back()) {
    // the last segment has not begun at t (it was begun at this t, its start
    // computed from its strain to within rounding): it takes the rate instead
    segs.back().rate = rate;
  } else {
    segs.back().until_strain = strain_at(t);
    segs.push_back({rate});
  }
  *this = StrainSchedule(std::move(segs));
}

double AdaptiveRate::target(double pressure, double density, double d) const {
  // I = rate d sqrt(rho / P)  =>  rate = I sqrt(P / rho) / d
  if (!(pressure > 0.0) || !(density > 0.0)) return rate_min;
  return std::clamp(inertial_number * std::sqrt(pressure / density) / d, rate_min, rate_max);
}

double AdaptiveRate::next(double current, double pressure, double density, double d) const {
  const double want = target(pressure, density, d);
  return std::clamp(std::clamp(want, current / max_factor, current * max_factor), rate_min, rate_max);
}

double mass_density(const System& s) {
  const double m = s.model.mass * double(s.size());
  return m / s.box.volume();
}

Box Deformation::box_at(double t) const {
  const double dt = t - t_reference;
  const double f = compaction.empty() ? 1.0 : std::exp(-compaction.strain_at(dt));
  Box b = reference;
  b.lx = reference.lx * f;
  b.ly = reference.ly * f;
  b.lz = reference.lz * f;
  // tilts: the reference tilt scales with the box, the shear adds gamma * edge
  b.xy = reference.xy * f + shear_rate_xy * dt * b.ly;
  b.xz = reference.xz * f + shear_rate_xz * dt * b.lz;
  b.yz = reference.yz * f + shear_rate_yz * dt * b.lz;
  // keep the centre fixed
  const Vec3 c = reference.centre();
  b.lo = {0, 0, 0};
  b.lo = c - b.centre();
  return b;
}

static Box with_lattice(Box b, int u_xy, int u_xz, int u_yz) {
  const double xy = b.xy, xz = b.xz, yz = b.yz;
  b.xy = xy + u_xy * b.lx;
  b.xz = xz + u_xz * b.lx + u_yz * xy;
  b.yz = yz + u_yz * b.ly;
  return b;
}

Box Deformation::current_box(double t) const { return with_lattice(box_at(t), u_xy, u_xz, u_yz); }

bool Deformation::flip(Box& box) {
  bool flipped = false;
  // yz first (it changes xz), then xz, then xy, as LAMMPS does
  auto reduce = [](double tilt, double edge) { return -std::round(tilt / edge); };
  if (std::abs(box.yz) > 0.5 * box.ly * (1 + 1e-12)) {
    const int n = int(reduce(box.yz, box.ly));
    box.xz += n * box.xy;
    box.yz += n * box.ly;
    // c' = c + n b: u_xz += n u_xy, u_yz += n
    u_xz += n * u_xy;
    u_yz += n;
    flipped = true;
  }
  if (std::abs(box.xz) > 0.5 * box.lx * (1 + 1e-12)) {
    const int n = int(reduce(box.xz, box.lx));
    box.xz += n * box.lx;
    u_xz += n;
    flipped = true;
  }
  if (std::abs(box.xy) > 0.5 * box.lx * (1 + 1e-12)) {
    const int n = int(reduce(box.xy, box.lx));
    box.xy += n * box.lx;
    u_xy += n;
    flipped = true;
  }
  return flipped;
}

void remap_affine(System& s, const Box& from, const Box& to) {
  std::vector<Vec3>& x = s.particles.x;
  const std::size_t n = x.size();
  if (from.orthogonal() && to.orthogonal()) {
    // x -> c' + (L'/L)(x - c): the same map, fewer operations
    const OrthogonalRemap map(from, to);
#pragma omp parallel for schedule(static) if (n >= parallel_min_particles)
    for (std::size_t i = 0; i < n; ++i) x[i] = map(x[i]);
    return;
  }
#pragma omp parallel for schedule(static) if (n >= parallel_min_particles)
  for (std::size_t i = 0; i < n; ++i) x[i] = to.to_cartesian(from.to_fractional(x[i]));
}

void apply_strain(System& s, const double e[6]) {
  // x -> c + (I + E)(x - c), E upper triangular (xx, yy, zz, xy, xz, yz)
  const Box from = s.box;
  const Vec3 c = from.centre();
  auto map = [&](const Vec3& u) {
    return Vec3{(1 + e[0]) * u.x + e[3] * u.y + e[4] * u.z, (1 + e[1]) * u.y + e[5] * u.z, (1 + e[2]) * u.z};
  };
  Box to = from;
  const Vec3 a = map(from.a()), b = map(from.b()), cc = map(from.c());
  to.lx = a.x;
  to.xy = b.x;
  to.ly = b.y;
  to.xz = cc.x;
  to.yz = cc.y;
  to.lz = cc.z;
  to.lo = {0, 0, 0};
  to.lo = c - to.centre();
  for (Vec3& x : s.particles.x) x = c + map(x - c);
  s.box = to;
  s.contacts.invalidate();
}

}  // namespace gp
