#include "core/measure/nonaffine.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/forces/forces.hpp"
#include "core/forces/tally.hpp"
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
    throw std::logic_error("nonaffine_stats: " + std::to_string(s.nonaffine.size()) +
                           " tracked displacements for " + std::to_string(n) + " particles");
  NonaffineStats out;
  if (n == 0) return out;
  struct Block { CompensatedSum u, u2; double max = 0.0; };
  const std::size_t nblocks = (n + force_block_size - 1) / force_block_size;
  std::vector<Block> blocks(nblocks);
#pragma omp parallel for schedule(static)
  for (std::size_t b = 0; b < nblocks; ++b) {
    const std::size_t i1 = std::min(n, (b + 1) * force_block_size);
    for (std::size_t i = b * force_block_size; i < i1; ++i) {
      const double u2 = norm2(nonaffine_displacement(s, i));
      const double u = std::sqrt(u2);
      blocks[b].u.add(u); blocks[b].u2.add(u2);
      blocks[b].max = std::max(blocks[b].max, u);
    }
  }
  CompensatedSum u, u2;
  for (const Block& b : blocks) { u.add(b.u.value()); u2.add(b.u2.value()); out.max = std::max(out.max, b.max); }
  out.mean = u.value() / double(n);
  out.rms = std::sqrt(u2.value() / double(n));
  return out;
}

}  // namespace gp
