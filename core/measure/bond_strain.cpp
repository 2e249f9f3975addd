#include "core/measure/bond_strain.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/forces/exact_sum.hpp"
#include "core/forces/forces.hpp"
#include "core/system/system.hpp"

namespace gp {

std::uint64_t StrainHistogram::total() const {
  std::uint64_t t = underflow + overflow;
  for (std::uint64_t c : counts) t += c;
  return t;
}

std::ptrdiff_t StrainHistogram::bin_of(double value) const {
  if (!(value >= edges.front())) return -1;  // NaN counts as underflow too
  if (value >= edges.back()) return std::ptrdiff_t(bins());
  // first edge above the value, minus one: exact with respect to the edges
  const auto it = std::upper_bound(edges.begin(), edges.end(), value);
  return std::ptrdiff_t(it - edges.begin()) - 1;
}

StrainHistogram StrainHistogram::log_spaced(double lo, double hi, std::size_t bins) {
  if (!(lo > 0) || !(hi > lo) || !std::isfinite(hi) || bins == 0)
    throw std::invalid_argument("log-spaced strain bins need 0 < min < max and at least one bin, got min " +
                                std::to_string(lo) + ", max " + std::to_string(hi) + ", bins " + std::to_string(bins));
  StrainHistogram h;
  h.edges.resize(bins + 1);
  const double ratio = std::log(hi / lo);
  for (std::size_t k = 0; k <= bins; ++k) h.edges[k] = lo * std::exp(ratio * double(k) / double(bins));
  h.edges.front() = lo;  // exactly the requested range
  h.edges.back() = hi;
  h.counts.assign(bins, 0);
  return h;
}

StrainHistogram StrainHistogram::linear(double lo, double hi, std::size_t bins) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo) || bins == 0)
    throw std::invalid_argument("linear strain bins need min < max and at least one bin, got min " +
                                std::to_string(lo) + ", max " + std::to_string(hi) + ", bins " + std::to_string(bins));
  StrainHistogram h;
  h.edges.resize(bins + 1);
  for (std::size_t k = 0; k <= bins; ++k) h.edges[k] = lo + (hi - lo) * double(k) / double(bins);
  h.edges.back() = hi;
  h.counts.assign(bins, 0);
  return h;
}

namespace {

void count(StrainHistogram& h, double value) {
  const std::ptrdiff_t b = h.bin_of(value);
  if (b < 0) ++h.underflow;
  else if (std::size_t(b) >= h.bins()) ++h.overflow;
  else ++h.counts[std::size_t(b)];
}

void merge(StrainHistogram& into, const StrainHistogram& from) {
  into.underflow += from.underflow;
  into.overflow += from.overflow;
  for (std::size_t k = 0; k < into.bins(); ++k) into.counts[k] += from.counts[k];
}

// What one block of particles contributes.
// (exact sums: the same totals for any thread count, memory order or split)
struct BlockSums {
  ExactSum e, abs_e, e2;
  double max = 0.0;
  std::uint64_t bonds = 0, compression = 0, plastic = 0;
  StrainHistogram comp, tens, lin;
};

}  // namespace

BondStrainStats bond_strain_stats(const System& s, const StrainHistogramOptions& o) {
  BondStrainStats out;
  out.compression = StrainHistogram::log_spaced(o.log_min, o.log_max, o.log_bins);
  out.tension = out.compression;
  out.linear = StrainHistogram::linear(o.linear_min, o.linear_max, o.linear_bins);
  const Bonds& b = s.bonds;
  if (b.empty()) return out;

  const std::size_t n = s.size();
  const std::size_t nblocks = (n + force_block_size - 1) / force_block_size;
  std::vector<BlockSums> blocks(nblocks);
  const Box& box = s.box;
  const std::vector<Vec3>& x = s.particles.x;
#pragma omp parallel for schedule(static)
  for (std::size_t blk = 0; blk < nblocks; ++blk) {
    BlockSums& t = blocks[blk];
    t.comp = out.compression;
    t.tens = out.tension;
    t.lin = out.linear;
    const std::size_t i1 = std::min(n, (blk + 1) * force_block_size);
    for (std::size_t i = blk * force_block_size; i < i1; ++i)
      // each bond once: the copy in the row of its lower index
      for (std::size_t k = b.row_begin(i); k < b.row_end(i); ++k) {
        if (b.partner[k] <= i) continue;
        // the same minimum image as the bond kernel, from i to j
        const double r = norm(box.minimum_image(x[b.partner[k]] - x[i]));
        const double e = (r - b.r0[k]) / b.r0[k];
        const double a = std::abs(e);
        ++t.bonds;
        t.e.add(e);
        t.abs_e.add(a);
        t.e2.add(e * e);
        t.max = std::max(t.max, a);
        if (b.activated[k]) ++t.plastic;
        if (e < 0) {
          ++t.compression;
          count(t.comp, a);
        } else count(t.tens, a);
        count(t.lin, e);
      }
  }
  // exact sums and integer counts: the same totals in any order of the blocks
  ExactSum e, abs_e, e2;
  for (const BlockSums& t : blocks) {
    e.merge(t.e);
    abs_e.merge(t.abs_e);
    e2.merge(t.e2);
    out.max = std::max(out.max, t.max);
    out.bonds += t.bonds;
    out.compression_bonds += t.compression;
    out.plastic_bonds += t.plastic;
    merge(out.compression, t.comp);
    merge(out.tension, t.tens);
    merge(out.linear, t.lin);
  }
  out.tension_bonds = out.bonds - out.compression_bonds;
  if (out.bonds > 0) {
    const double nb = double(out.bonds);
    out.mean = e.value() / nb;
    out.mean_abs = abs_e.value() / nb;
    out.rms = std::sqrt(e2.value() / nb);
    out.frac_plastic = double(out.plastic_bonds) / nb;
  }
  return out;
}

}  // namespace gp
