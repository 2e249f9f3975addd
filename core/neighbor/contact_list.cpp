#include "core/neighbor/contact_list.hpp"
#include "core/state/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/neighbor/cell_grid.hpp"
#include "core/state/bonds.hpp"
#include "core/state/particles.hpp"

namespace gp {

std::uint64_t ContactList::next_generation() {
  static std::atomic<std::uint64_t> made{0};
  return ++made;
}

namespace {

struct Binned {
  std::vector<std::uint32_t> start;  // cell c holds order[start[c], start[c+1])
  std::vector<std::uint32_t> order;
};

}  // namespace

void ContactList::build(Particles& p, const Bonds* bonds, const Box& box, bool wrap) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t n = p.size();
  if (wrap)
    for (std::size_t i = 0; i < n; ++i) box.wrap(p.x[i], p.image[i]);
  const double reach = cutoff + skin;
  const double reach2 = reach * reach;
  const CellGrid g(box, reach);
  const std::size_t ncells = g.cells();

  s_ref.resize(n);
  std::vector<std::uint32_t> cell(n);
  Binned bins;
  bins.start.assign(ncells + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    s_ref[i] = box.to_fractional(p.x[i]);
    const std::size_t c = g.index_of(s_ref[i]);
    cell[i] = std::uint32_t(c);
    ++bins.start[c + 1];
  }
  for (std::size_t c = 0; c < ncells; ++c) bins.start[c + 1] += bins.start[c];
  bins.order.resize(n);
  {
    std::vector<std::uint32_t> fill(bins.start.begin(), bins.start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) bins.order[fill[cell[i]]++] = std::uint32_t(i);
  }

  // Rows are built per fixed block of particles, then concatenated in order.
  constexpr std::size_t block = 1024;
  const std::size_t nblocks = (n + block - 1) / block;
  std::vector<std::vector<ContactEntry>> rows(nblocks);
  std::vector<std::uint32_t> count(n, 0);
#pragma omp parallel for schedule(dynamic) if (n >= parallel_min_particles)
  for (std::size_t b = 0; b < nblocks; ++b) {
    std::vector<ContactEntry>& out = rows[b];
    std::vector<ContactEntry> row;
    for (std::size_t i = b * block; i < std::min(n, (b + 1) * block); ++i) {
      row.clear();
      // the stencil of cells and the periodic images they stand for
      g.for_each_stencil_cell(cell[i], box, [&](std::size_t cc, int wx, int wy, int wz, const Vec3& shift) {
        for (std::uint32_t q = bins.start[cc]; q < bins.start[cc + 1]; ++q) {
          const std::uint32_t j = bins.order[q];
          if (j == i && wx == 0 && wy == 0 && wz == 0) continue;
          const Vec3 d = (p.x[j] - p.x[i]) + shift;
          if (norm2(d) >= reach2) continue;
          if (bonds && !bonds->empty() && bonds->bonded(i, j)) continue;
          row.push_back({j, std::int8_t(wx), std::int8_t(wy), std::int8_t(wz)});
        }
      });
      std::sort(row.begin(), row.end(), [](const ContactEntry& a, const ContactEntry& c) {
        if (a.j != c.j) return a.j < c.j;
        if (a.iz != c.iz) return a.iz < c.iz;
        if (a.iy != c.iy) return a.iy < c.iy;
        return a.ix < c.ix;
      });
      count[i] = std::uint32_t(row.size());
      out.insert(out.end(), row.begin(), row.end());
    }
  }
  offset.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) offset[i + 1] = offset[i] + count[i];
  entries.resize(offset[n]);
  for (std::size_t b = 0; b < nblocks; ++b)
    std::copy(rows[b].begin(), rows[b].end(), entries.begin() + offset[std::min(n, b * block)]);
  box_ref = box;
  ++builds;
  generation = next_generation();
  build_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool ContactList::needs_rebuild(const Particles& p, const Box& box) const {
  if (!valid() || s_ref.size() != p.size()) return true;
  return rebuild_due(max_displacement(p, box), box);
}

double ContactList::max_displacement(const Particles& p, const Box& box) const {
  // Largest displacement since the build, in the current box.
  double max2 = 0.0;
  const std::size_t n = p.size();
#pragma omp parallel for simd reduction(max : max2) schedule(static) if (n >= parallel_min_particles)
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 ds = box.to_fractional(p.x[i]) - s_ref[i];
    max2 = std::max(max2, norm2(box.h_times(ds)));
  }
  return std::sqrt(max2);
}

bool ContactList::rebuild_due(double moved, const Box& box) const {
  // Affine change of a separation of length d + skin: |(H H_ref^-1 - I) u|
  // <= ||H H_ref^-1 - I||_F |u|.
  double frob2 = 0.0;
  const Vec3 e[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (const Vec3& u : e) {
    const Vec3 mapped = box.h_times(box_ref.to_fractional(box_ref.lo + u)) - u;
    frob2 += norm2(mapped);
  }
  const double affine = std::sqrt(frob2) * (cutoff + skin);
  return 2.0 * moved + affine > skin;
}

}  // namespace gp
