#include "core/system/system.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

namespace gp {

void System::sort_spatially() {
  const std::size_t n = size();
  if (n < 2) return;
  const auto w = box.perpendicular_widths();
  constexpr double cell_width = 2.0;  // units of d
  std::uint64_t cells[3];
  for (int k = 0; k < 3; ++k) cells[k] = std::max<std::uint64_t>(1, std::uint64_t(w[k] / (cell_width * model.d)));
  std::vector<std::uint64_t> key(n);
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 s = box.to_fractional(particles.x[i]);
    std::uint64_t c[3];
    for (int k = 0; k < 3; ++k) {
      const double u = s[k] - std::floor(s[k]);
      c[k] = std::min<std::uint64_t>(cells[k] - 1, std::uint64_t(u * double(cells[k])));
    }
    key[i] = (c[2] * cells[1] + c[1]) * cells[0] + c[0];
  }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return key[a] != key[b] ? key[a] < key[b] : particles.id[a] < particles.id[b];
  });
  particles.permute(order);
  if (!bonds.empty()) bonds.permute(order);
  if (!nonaffine.empty()) {
    // the tracked non-affine displacements follow their particles
    std::vector<Vec3> moved(n);
    for (std::size_t k = 0; k < n; ++k) moved[k] = nonaffine[order[k]];
    nonaffine = std::move(moved);
    if (nonaffine_comp.size() == n) {
      std::vector<Vec3> comp(n);
      for (std::size_t k = 0; k < n; ++k) comp[k] = nonaffine_comp[order[k]];
      nonaffine_comp = std::move(comp);
    }
  }
  contacts.invalidate();
}

void System::check() const {
  const Particles& p = particles;
  const std::size_t n = p.n_local;
  if (p.id.size() != n || p.x.size() != n || p.v.size() != n || p.f.size() != n || p.image.size() != n ||
      p.type.size() != n || p.grain.size() != n)
    throw std::invalid_argument("particle arrays of unequal length");
  if (!(box.lx > 0 && box.ly > 0 && box.lz > 0)) throw std::invalid_argument("box edge lengths must be positive");
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k)
      if (!std::isfinite(p.x[i][k]) || !std::isfinite(p.v[i][k]))
        throw std::invalid_argument("particle " + std::to_string(p.id[i]) + " has a non-finite position or velocity");
  if (!bonds.empty()) {
    if (bonds.offset.size() != n + 1) throw std::invalid_argument("bond rows do not match the particle count");
    for (double r0 : bonds.r0)
      if (!(r0 > 0)) throw std::invalid_argument("bond with non-positive built length r0");
    // the half list's copies of r0 and e_p are the entries' own, to the bit
    if (bonds.half_valid()) {
      const BondHalfList& h = bonds.half;
      for (std::size_t b = 0; b < h.e_p.size(); ++b)
        if (std::memcmp(&h.e_p[b], &bonds.e_p[h.upper[b]], 8) != 0 ||
            std::memcmp(&h.e_p[b], &bonds.e_p[h.lower[b]], 8) != 0 ||
            std::memcmp(&h.r0[b], &bonds.r0[h.upper[b]], 8) != 0)
          throw std::invalid_argument("bond between particles " + std::to_string(p.id[h.lower_end(b)]) + " and " +
                                      std::to_string(p.id[h.upper_end(b)]) +
                                      ": the half list's copy of r0 or e_p differs");
    }
  }
  if (!(model.eps_p > 0)) throw std::invalid_argument("eps_p must be positive");
  check_effects(effects);
}

}  // namespace gp
