#include "core/forces/forces.hpp"

#include <omp.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "core/forces/row_pass.hpp"
#include "core/state/parallel.hpp"
#include "core/system/system.hpp"

namespace gp {

void reference_force_sums(System& s, bool tally, TallySums& out) {
  const std::size_t n = s.size();
  const std::size_t nblocks = (n + force_block_size - 1) / force_block_size;
  const RowPass rows(s, tally);
  const bool summed = tally || rows.watch;
  // one exact sum per thread: merged in any order, the same totals
  std::vector<TallySums> sums(summed ? std::size_t(omp_get_max_threads()) : 0);
#pragma omp parallel if (n >= parallel_min_particles)
  {
    static thread_local TallySums scratch;  // untallied and unwatched: nothing is added to it
    TallySums& t = summed ? sums[std::size_t(omp_get_thread_num())] : scratch;
#pragma omp for schedule(static)
    for (std::size_t b = 0; b < nblocks; ++b) {
      const std::size_t i0 = b * force_block_size;
      const std::size_t i1 = std::min(n, i0 + force_block_size);
      rows.bonds(i0, i1, t);
      rows.finish(i0, i1, t);
    }
  }
  out = TallySums{};
  if (!summed) return;
  for (std::size_t k = 1; k < sums.size(); ++k) sums[0].merge(sums[k]);
  if (rows.watch) s.watched_bond_strain = std::max(s.watched_bond_strain, sums[0].max_bond_strain);
  if (tally) out = std::move(sums[0]);
  else out.max_bond_strain = sums[0].max_bond_strain;
}

ForceTally reference_forces(System& s, bool tally) {
  TallySums sums;
  reference_force_sums(s, tally, sums);
  return tally ? sums.value() : ForceTally{};
}

}  // namespace gp
