#pragma once
// The solid region of a granular packing, indexed for fast point tests: the
// union of all particles (spheres of diameter model.d, periodic images
// included) and the convex hulls of all grains (particles sharing a grain id
// > 0). Used by the Monte Carlo packing fraction (measure_phi).
//
// Layout: a grid of bins, about bin_width (units of d) wide, in the box's
// fractional coordinates, so triclinic cells are binned like orthogonal ones.
//  - Hulls come from Qhull, one per grain, after unwrapping the grain around
//    its centre with the minimum image (every particle of a grain must lie
//    within half the cell of the grain's centre, not of its first particle).
//    Each hull is a set of facet half-spaces n.x + b <= 0.
//    An octree walk over bin-index ranges classifies every bin the hull's
//    bounding box overlaps: outside (dropped), entirely inside (the bin is
//    marked full: any point in it is solid, no test), or cut by the hull's
//    boundary: the bin gets an entry holding only the facets whose plane has
//    a bin corner on its outside, which is exact for points in the bin (a
//    point violating a facet puts a corner of its bin on the same side).
//  - Spheres are registered in every non-full bin their bounding box
//    overlaps, with the centre of the periodic image that overlaps that bin.
// A point then looks at its own bin only. Verdicts do not depend on the
// order of construction or on threads.
#include <cstdint>
#include <vector>

#include "core/state/box.hpp"
#include "core/state/vec3.hpp"

namespace gp {

struct System;

class SolidIndex {
 public:
  // bin_width: target bin edge in units of model.d (bins are at least this wide).
  explicit SolidIndex(const System& s, double bin_width = 1.0);

  // Is the point with fractional coordinates f (each in [0, 1)) solid?
  bool solid_fractional(const Vec3& f) const {
    const std::size_t b = bin_of(f);
    const Bin here = bin_[b], next = bin_[b + 1];  // one cache line (mostly)
    if (here.hull & full_flag) return true;
    const Vec3 p = box_.to_cartesian(f);
    for (std::uint32_t e = here.hull, e1 = next.hull & ~full_flag; e < e1; ++e)
      if (inside_planes(p, entry_[e], entry_[e + 1])) return true;
    for (std::uint32_t k = here.sphere; k < next.sphere; ++k)
      if (norm2(p - centre_[k]) < r2_) return true;
    return false;
  }

  std::size_t hulls() const { return hulls_; }       // grains with a hull of non-zero volume
  std::size_t flat_grains() const { return flat_; }  // grains whose particles span no volume
  std::size_t bins() const { return bin_.size() - 1; }
  std::size_t full_bins() const { return full_bins_; }
  std::size_t sphere_entries() const { return centre_.size(); }
  std::size_t hull_entries() const { return entry_.empty() ? 0 : entry_.size() - 1; }

  struct Plane {
    double nx, ny, nz, b;
  };  // unit outward normal, n.x + b <= 0 inside

 private:
  std::size_t bin_of(const Vec3& f) const {
    std::size_t i[3];
    for (int k = 0; k < 3; ++k) {
      const auto c = static_cast<std::size_t>(f[k] * double(nb_[k]));
      i[k] = c < nb_[k] ? c : nb_[k] - 1;  // f = 1 - ulp can round up
    }
    return (i[2] * nb_[1] + i[1]) * nb_[0] + i[0];
  }
  bool inside_planes(const Vec3& p, std::uint32_t e0, std::uint32_t e1) const {
    for (std::uint32_t k = e0; k < e1; ++k) {
      const Plane& q = plane_[k];
      if (q.nx * p.x + q.ny * p.y + q.nz * p.z + q.b > 0.0) return false;
    }
    return true;
  }

  Box box_;
  std::size_t nb_[3] = {1, 1, 1};
  double r2_ = 0.25;  // sphere radius squared, d^2
  // Per bin (plus a sentinel): first sphere centre and first hull entry; the
  // ranges end where the next bin's begin. Bit 31 of `hull` marks a bin
  // entirely inside some hull. Packed together so a point touches one line.
  static constexpr std::uint32_t full_flag = 0x80000000u;
  struct Bin {
    std::uint32_t sphere = 0, hull = 0;
  };
  std::vector<Bin> bin_;
  std::vector<std::uint32_t> entry_;  // entry e holds planes [entry_[e], entry_[e+1]) (one past the end: sentinel)
  std::vector<Plane> plane_;          // facet planes, offsets already shifted to the primary cell
  std::vector<Vec3> centre_;          // sphere image centres, cartesian, d
  std::size_t hulls_ = 0, flat_ = 0, full_bins_ = 0;
};

}  // namespace gp
