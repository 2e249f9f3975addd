#include "core/build/replicate.hpp"

#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/system/system.hpp"

namespace gp {

System replicated(const System& one, int r) {
  System out;
  out.model = one.model;
  out.box = one.box;
  out.box.lx *= r;
  out.box.ly *= r;
  out.box.lz *= r;
  const std::size_t n = one.size();
  const Vec3 edge{one.box.lx, one.box.ly, one.box.lz};
  auto index = [&](std::size_t i, const int c[3]) {
    return ((std::size_t(c[2]) * std::size_t(r) + std::size_t(c[1])) * std::size_t(r) + std::size_t(c[0])) * n + i;
  };
  int c[3];
  for (c[2] = 0; c[2] < r; ++c[2])
    for (c[1] = 0; c[1] < r; ++c[1])
      for (c[0] = 0; c[0] < r; ++c[0])
        for (std::size_t i = 0; i < n; ++i)
          out.particles.add(std::int64_t(index(i, c) + 1),
                            one.particles.x[i] + Vec3{c[0] * edge.x, c[1] * edge.y, c[2] * edge.z});
  std::vector<BondPair> pairs;
  for (const BondPair& b : one.bonds.pairs()) {
    const Vec3 d = one.box.minimum_image(one.particles.x[b.j] - one.particles.x[b.i]);
    for (c[2] = 0; c[2] < r; ++c[2])
      for (c[1] = 0; c[1] < r; ++c[1])
        for (c[0] = 0; c[0] < r; ++c[0]) {
          // the copy of j that lies at x_i + d
          int cj[3];
          for (int k = 0; k < 3; ++k) {
            const double t = one.particles.x[b.i][k] + c[k] * edge[k] + d[k] - one.particles.x[b.j][k];
            cj[k] = ((int(std::lround(t / edge[k])) % r) + r) % r;
          }
          std::uint32_t i = std::uint32_t(index(b.i, c)), j = std::uint32_t(index(b.j, cj));
          if (i > j) std::swap(i, j);
          pairs.push_back({i, j, b.r0});
        }
  }
  out.bonds = Bonds::from_pairs(out.size(), pairs);
  return out;
}

}  // namespace gp
