#include "core/measure/excess_strain.hpp"
#include "core/state/parallel.hpp"

#include <algorithm>
#include <cmath>

#include "core/system/system.hpp"

namespace gp {

std::vector<double> per_particle_excess_strain(const System& s) {
  const std::size_t n = s.size();
  const Bonds& b = s.bonds;
  std::vector<double> out(n, 0.0);
  if (b.empty()) return out;
#pragma omp parallel for schedule(static) if (n >= parallel_min_particles)
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k0 = b.row_begin(i), k1 = b.row_end(i);
    if (k0 == k1) continue;
    double sum = 0.0;
    for (std::size_t k = k0; k < k1; ++k) {
      const double r = norm(s.box.minimum_image(s.particles.x[b.partner[k]] - s.particles.x[i]));
      sum += std::max(0.0, std::abs((r - b.r0[k]) / b.r0[k]) - s.model.eps_p);
    }
    out[i] = sum / double(k1 - k0);
  }
  return out;
}

}  // namespace gp
