#pragma once
// Repulsive spherical wall of radius R about a centre: a particle whose
// surface passes the wall (overlap = |x - c| + d/2 - R > 0) is pushed back
// towards the centre with force k_wall * overlap; energy k_wall overlap^2 / 2.
// Used to smooth the surface of a grain cut from an amorphous packing. An
// external force: it adds no pair virial.
#include "core/state/vec3.hpp"

namespace gp {

struct WallSpherical {
  Vec3 centre;
  double radius;
  double k;
  double d;

  // Force on a particle at x (added to f); returns its energy.
  double apply(const Vec3& x, Vec3& f) const {
    const Vec3 rel = x - centre;
    const double s = norm(rel);
    const double overlap = s + 0.5 * d - radius;
    if (overlap <= 0.0 || s == 0.0) return 0.0;
    f -= (k * overlap / s) * rel;
    return 0.5 * k * overlap * overlap;
  }
};

}  // namespace gp
