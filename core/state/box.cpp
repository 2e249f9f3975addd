#include "core/state/box.hpp"

#include <cmath>

namespace gp {

std::array<double, 3> Box::perpendicular_widths() const {
  const double v = volume();
  return {v / norm(cross(b(), c())), v / norm(cross(c(), a())), v / norm(cross(a(), b()))};
}

void Box::wrap(Vec3& x, std::array<int, 3>& image) const {
  const Vec3 s = to_fractional(x);
  const int nx = static_cast<int>(std::floor(s.x));
  const int ny = static_cast<int>(std::floor(s.y));
  const int nz = static_cast<int>(std::floor(s.z));
  if ((nx | ny | nz) == 0) return;  // inside: leave the bits untouched
  // Subtract whole periods so the position moves by exactly one edge vector
  // per period; a point left a round-off outside a face is clamped later by
  // the cell binning, never moved again.
  x -= h_times({double(nx), double(ny), double(nz)});
  image[0] += nx;
  image[1] += ny;
  image[2] += nz;
}

}  // namespace gp
