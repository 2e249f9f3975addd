#include "core/measure/nonaffine.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/forces/exact_sum.hpp"
#include "core/forces/forces.hpp"
#include "core/system/system.hpp"

namespace gp {

void start_nonaffine_tracking(System& s) {
  s.nonaffine.assign(s.size(), Vec3{0, 0, 0});
  s.nonaffine_comp.assign(s.size(), Vec3{0, 0, 0});
}

void stop_nonaffine_tracking(System& s) {
  s.nonaffine = {};
  s.nonaffine_comp = {};
}

void ensure_nonaffine_comp(System& s) {
  if (s.nonaffine_comp.size() != s.nonaffine.size()) s.nonaffine_comp.assign(s.nonaffine.size(), Vec3{0, 0, 0});
}

Vec3 nonaffine_displacement(const System& s, std::size_t i) {
  return s.nonaffine_comp.size() == s.nonaffine.size() ? s.nonaffine[i] + s.nonaffine_comp[i] : s.nonaffine[i];
}

NonaffineStats nonaffine_stats(const System& s) {
  const std::size_t n = s.size();
  if (s.nonaffine.empty() && n > 0)
    throw std::logic_error("nonaffine_stats: non-affine tracking was not started (call start_nonaffine_tracking)");
  if (s.nonaffine.size() != n)
    throw std::logic_error("nonaffine_stats: " + std::to_string(s.nonaffine.size()) + " tracked displacements for " +
                           std::to_string(n) + " particles");
  NonaffineStats out;
  if (n == 0) return out;
  // each particle's |u| and |u|^2 into exact sums per thread: the same
  // totals for any thread count, memory order or split of the particles
  struct Sums {
    ExactSum u, u2;
    double max = 0.0;
  };
  std::vector<Sums> sums(static_cast<std::size_t>(omp_get_max_threads()));
#pragma omp parallel
  {
    Sums& c = sums[std::size_t(omp_get_thread_num())];
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      const double u2 = norm2(nonaffine_displacement(s, i));
      const double u = std::sqrt(u2);
      c.u.add(u);
      c.u2.add(u2);
      c.max = std::max(c.max, u);
    }
  }
  ExactSum u, u2;
  for (const Sums& c : sums) {
    u.merge(c.u);
    u2.merge(c.u2);
    out.max = std::max(out.max, c.max);
  }
  out.mean = u.value() / double(n);
  out.rms = std::sqrt(u2.value() / double(n));
  return out;
}

}  // namespace gp
