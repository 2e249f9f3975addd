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
  // Calls visit(cell, wx, wy, wz, shift) for every cell of the stencil
  // around cell `c` (z-major) with the periodic image (wx, wy, wz) it stands
  // for and that image's shift h n: one walk for every build, so all list
  // the same candidates with the same bits.
  template <class Visit>
  void for_each_stencil_cell(std::size_t c, const Box& box, Visit&& visit) const {
    const int ci[3] = {int(c % n[0]), int(c / n[0] % n[1]), int(c / (std::size_t(n[0]) * n[1]))};
    for (int oz = -range[2]; oz <= range[2]; ++oz) {
      const int cz = ci[2] + oz, wz = int(std::floor(double(cz) / n[2])), mz = cz - wz * n[2];
      for (int oy = -range[1]; oy <= range[1]; ++oy) {
        const int cy = ci[1] + oy, wy = int(std::floor(double(cy) / n[1])), my = cy - wy * n[1];
        for (int ox = -range[0]; ox <= range[0]; ++ox) {
          const int cx = ci[0] + ox, wx = int(std::floor(double(cx) / n[0])), mx = cx - wx * n[0];
          visit((std::size_t(mz) * n[1] + my) * n[0] + mx, wx, wy, wz,
                box.h_times({double(wx), double(wy), double(wz)}));
        }
      }
    }
  }
};

}  // namespace gp
