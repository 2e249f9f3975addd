#include "core/forces/forces.hpp"

#include <algorithm>
#include <vector>

#include "core/forces/row_pass.hpp"
#include "core/state/parallel.hpp"
#include "core/system/system.hpp"

namespace gp {

ForceTally sum_tallies(const ForceTally* blocks, std::size_t n) {
  CompensatedSum eb, ec, ew, w[6];
  ForceTally out;
  for (std::size_t b = 0; b < n; ++b) {
    eb.add(blocks[b].e_bond); ec.add(blocks[b].e_contact); ew.add(blocks[b].e_wall);
    for (int c = 0; c < 6; ++c) w[c].add(blocks[b].virial.v[c]);
    out.contact_entries += blocks[b].contact_entries;
    out.yield_entries += blocks[b].yield_entries;
    out.max_bond_strain = std::max(out.max_bond_strain, blocks[b].max_bond_strain);
  }
  out.e_bond = eb.value(); out.e_contact = ec.value(); out.e_wall = ew.value();
  for (int c = 0; c < 6; ++c) out.virial.v[c] = w[c].value();
  return out;
}

ForceTally reference_forces(System& s, bool tally) {
  const std::size_t n = s.size();
  const std::size_t nblocks = (n + force_block_size - 1) / force_block_size;
  const RowPass rows(s, tally);
  const bool per_block = tally || rows.watch;
  std::vector<ForceTally> blocks(per_block ? nblocks : 0);
#pragma omp parallel if (n >= parallel_min_particles)
  {
    ForceTally scratch;
#pragma omp for schedule(static)
    for (std::size_t b = 0; b < nblocks; ++b) {
      const std::size_t i0 = b * force_block_size;
      const std::size_t i1 = std::min(n, i0 + force_block_size);
      ForceTally& t = per_block ? blocks[b] : scratch;
      rows.bonds(i0, i1, t);
      rows.finish(i0, i1, t);
    }
  }
  if (!per_block) return ForceTally{};
  const ForceTally sum = sum_tallies(blocks.data(), nblocks);
  if (rows.watch) s.watched_bond_strain = std::max(s.watched_bond_strain, sum.max_bond_strain);
  return tally ? sum : ForceTally{};
}

}  // namespace gp
