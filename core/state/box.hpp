#pragma once
// The periodic simulation cell: a triclinic box in LAMMPS's convention.
//
// Edge vectors a = (lx, 0, 0), b = (xy, ly, 0), c = (xz, yz, lz); a point is
// x = lo + h s with s the fractional coordinates in [0, 1)^3 and h the upper
// triangular matrix whose columns are a, b, c. Orthogonal boxes are the
// common case (all tilts zero); tilts appear when the box is sheared.
#include <array>

#include "core/state/vec3.hpp"

namespace gp {

struct Box {
  Vec3 lo{0, 0, 0};
  double lx = 1, ly = 1, lz = 1;  // edge lengths, units of d
  double xy = 0, xz = 0, yz = 0;  // tilt factors, units of d

  static Box cube(double side) { return Box{{0, 0, 0}, side, side, side}; }

  double volume() const { return lx * ly * lz; }
  bool orthogonal() const { return xy == 0.0 && xz == 0.0 && yz == 0.0; }
  Vec3 centre() const { return lo + 0.5 * (a() + b() + c()); }
  Vec3 a() const { return {lx, 0, 0}; }
  Vec3 b() const { return {xy, ly, 0}; }
  Vec3 c() const { return {xz, yz, lz}; }

  // Distance between the two faces of the cell normal to a, b, c (V / |b x c| ...).
  // A sphere of radius r spans r / width[k] in fractional coordinate k.
  std::array<double, 3> perpendicular_widths() const;

  Vec3 to_fractional(const Vec3& x) const {
    const Vec3 d = x - lo;
    const double sz = d.z / lz;
    const double sy = (d.y - yz * sz) / ly;
    const double sx = (d.x - xy * sy - xz * sz) / lx;
    return {sx, sy, sz};
  }
  Vec3 to_cartesian(const Vec3& s) const {
    return {lo.x + lx * s.x + xy * s.y + xz * s.z, lo.y + ly * s.y + yz * s.z, lo.z + lz * s.z};
  }
  // h times a vector of fractional displacements (no origin).
  Vec3 h_times(const Vec3& s) const { return {lx * s.x + xy * s.y + xz * s.z, ly * s.y + yz * s.z, lz * s.z}; }

  // Nearest periodic image of a displacement (see PeriodicImage).
  Vec3 minimum_image(const Vec3& d) const;

  // Maps x into the primary cell; `image` counts the periods removed so that
  // unwrapped = wrapped + image . (a, b, c).
  void wrap(Vec3& x, std::array<int, 3>& image) const;

  // Unwrapped position from a wrapped one and its image counts.
  Vec3 unwrap(const Vec3& x, const std::array<int, 3>& image) const {
    return x + h_times({double(image[0]), double(image[1]), double(image[2])});
  }
};

// Minimum image with the inverse edge lengths precomputed, for the kernels.
// Valid when |d| is below half the smallest perpendicular width and tilts
// are within half an edge (what flipping keeps). Branch-free, and
// antisymmetric to the bit: image(-d) == -image(d), so both copies of a bond
// see the same length.
template <bool Triclinic>
struct PeriodicImage {
  double lx, ly, lz, xy, xz, yz, ilx, ily, ilz;
  explicit PeriodicImage(const Box& b)
      : lx(b.lx), ly(b.ly), lz(b.lz), xy(b.xy), xz(b.xz), yz(b.yz), ilx(1.0 / b.lx), ily(1.0 / b.ly), ilz(1.0 / b.lz) {}
  Vec3 operator()(Vec3 d) const {
    const double nz = __builtin_nearbyint(d.z * ilz);
    d.z -= nz * lz;
    if constexpr (Triclinic) {
      d.y -= nz * yz;
      d.x -= nz * xz;
    }
    const double ny = __builtin_nearbyint(d.y * ily);
    d.y -= ny * ly;
    if constexpr (Triclinic) d.x -= ny * xy;
    const double nx = __builtin_nearbyint(d.x * ilx);
    d.x -= nx * lx;
    return d;
  }
};

inline Vec3 Box::minimum_image(const Vec3& d) const {
  return orthogonal() ? PeriodicImage<false>(*this)(d) : PeriodicImage<true>(*this)(d);
}

}  // namespace gp
