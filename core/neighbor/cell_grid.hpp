#pragma once
// The contact list's cell grid in fractional coordinates and the stencil
// that reaches every periodic image within `reach` of a point. Shared by
// the one-process build (contact_list.cpp) and a decomposed one, so both
// visit the same cells and images and so list the same candidates.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/state/box.hpp"

namespace gp {

struct CellGrid {
  int n[3];
  int range[3];
  explicit CellGrid(const Box& box, double reach) {
    const auto w = box.perpendicular_widths();
    for (int k = 0; k < 3; ++k) {
      n[k] = std::max(1, static_cast<int>(std::floor(w[k] / reach)));
      // a sphere of radius `reach` spans reach / w[k] in fractional units
      range[k] = static_cast<int>(std::ceil(reach / (w[k] / n[k]) - 1e-12));
      if (range[k] > 127)
        throw std::runtime_error("contact list: box too flat for the contact range (width " + std::to_string(w[k]) +
                                 ")");
    }
  }
  int cell_of(double s, int k) const {
    const int c = static_cast<int>(std::floor(s * n[k]));
    return std::clamp(c, 0, n[k] - 1);  // round-off just outside a face
  }
  std::size_t cells() const { return std::size_t(n[0]) * n[1] * n[2]; }
  std::size_t index_of(const Vec3& s) const {
    return (std::size_t(cell_of(s.z, 2)) * n[1] + cell_of(s.y, 1)) * n[0] + cell_of(s.x, 0);
  }
};

}  // namespace gp
