#include "core/measure/solid_index.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

#include <cstdio>
#include <memory>

// Qhull's reentrant C interface: the C++ headers of Debian's libqhullcpp
// (2020.2) do not compile as C++20 (template-id constructors).
extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include "core/system/system.hpp"

namespace gp {

namespace {

// Floor division and remainder for wrapping unwrapped bin indices.
inline long floor_div(long i, long n) { return (i >= 0 ? i : i - n + 1) / n; }

// What one grain's hull contributes, before merging into the grid.
struct HullCells {
  bool flat = false;
  std::vector<SolidIndex::Plane> planes;  // in the grain's unwrapped frame
  std::vector<std::size_t> full;          // wrapped bins entirely inside
  struct Leaf {
    std::size_t bin;                    // wrapped bin
    Vec3 shift;                         // h q: primary-cell point + shift = point in the hull frame
    std::vector<std::uint32_t> planes;  // facets that can reject a point of this bin
  };
  std::vector<Leaf> leaves;
};

struct Grid {
  Box box;
  long nb[3];
  std::size_t wrapped(long i, long j, long k, Vec3* shift) const {
    const long q[3] = {floor_div(i, nb[0]), floor_div(j, nb[1]), floor_div(k, nb[2])};
    if (shift) *shift = box.h_times({double(q[0]), double(q[1]), double(q[2])});
    const long w[3] = {i - q[0] * nb[0], j - q[1] * nb[1], k - q[2] * nb[2]};
    return (std::size_t(w[2]) * std::size_t(nb[1]) + std::size_t(w[1])) * std::size_t(nb[0]) + std::size_t(w[0]);
  }
  Vec3 corner(long i, long j, long k) const {
    return box.to_cartesian({double(i) / double(nb[0]), double(j) / double(nb[1]), double(k) / double(nb[2])});
  }
};

// Octree walk over the bin-index range [lo, hi) with the facets that may
// still reject a point of it (cand). Facets with every corner of the range
// inside are dropped (convexity: then every point of the range is inside);
// a facet with every corner outside empties the range.
void classify(const Grid& g, const std::vector<SolidIndex::Plane>& pl, const long lo[3], const long hi[3],
              const std::vector<std::uint32_t>& cand, HullCells& out) {
  Vec3 c[8];
  for (int m = 0; m < 8; ++m)
    c[m] = g.corner((m & 1) ? hi[0] : lo[0], (m & 2) ? hi[1] : lo[1], (m & 4) ? hi[2] : lo[2]);
  std::vector<std::uint32_t> keep;
  keep.reserve(cand.size());
  for (std::uint32_t f : cand) {
    const SolidIndex::Plane& q = pl[f];
    int outside = 0;
    for (int m = 0; m < 8; ++m) outside += (q.nx * c[m].x + q.ny * c[m].y + q.nz * c[m].z + q.b > 0.0);
    if (outside == 8) return;  // range entirely outside this facet
    if (outside > 0) keep.push_back(f);
  }
  if (keep.empty()) {  // range entirely inside the hull
    for (long k = lo[2]; k < hi[2]; ++k)
      for (long j = lo[1]; j < hi[1]; ++j)
        for (long i = lo[0]; i < hi[0]; ++i) out.full.push_back(g.wrapped(i, j, k, nullptr));
    return;
  }
  int a = 0;
  for (int k = 1; k < 3; ++k)
    if (hi[k] - lo[k] > hi[a] - lo[a]) a = k;
  if (hi[a] - lo[a] == 1) {  // a single bin cut by the boundary
    HullCells::Leaf leaf;
    leaf.bin = g.wrapped(lo[0], lo[1], lo[2], &leaf.shift);
    leaf.planes = std::move(keep);
    out.leaves.push_back(std::move(leaf));
    return;
  }
  const long mid = lo[a] + (hi[a] - lo[a]) / 2;
  long lo2[3] = {lo[0], lo[1], lo[2]}, hi1[3] = {hi[0], hi[1], hi[2]};
  hi1[a] = mid;
  lo2[a] = mid;
  classify(g, pl, lo, hi1, keep, out);
  classify(g, pl, lo2, hi, keep, out);
}

// Hull of one grain: unwrap around its centre, Qhull, classify bins.
HullCells hull_cells(const System& s, const Grid& g, const std::vector<std::size_t>& members) {
  HullCells out;
  if (members.size() < 4) {
    out.flat = true;
    return out;
  }
  const Box& box = s.box;
  // Unwrap about the grain's centre, not about its first particle: seen from a
  // surface particle the far side of a grain of radius R lies up to 2R away,
  // beyond half the cell in small boxes (8 grains of R = 3 d: half an edge is
  // 5.3 d at phi = 0.7), and the minimum image would fold it back. The centre:
  // first the circular mean of the fractional coordinates along each cell
  // vector (it needs no unwrapping and lies at the centre of a centrally
  // symmetric grain), then the mean of the coordinates unwrapped about the last
  // estimate until it stops moving. The grain must only lie within half the
  // cell of its centre (radius R < L/2).
  Vec3 ref;
  {
    const double two_pi = 2.0 * std::acos(-1.0);
    double sn[3] = {0, 0, 0}, cs[3] = {0, 0, 0};
    for (std::size_t i : members) {
      const Vec3 f = box.to_fractional(s.particles.x[i]);
      for (int k = 0; k < 3; ++k) {
        sn[k] += std::sin(two_pi * f[k]);
        cs[k] += std::cos(two_pi * f[k]);
      }
    }
    Vec3 fc;
    for (int k = 0; k < 3; ++k) fc[k] = std::atan2(sn[k], cs[k]) / two_pi;
    ref = box.to_cartesian(fc);
  }
  for (int pass = 0; pass < 16; ++pass) {
    Vec3 sum{0, 0, 0};
    for (std::size_t i : members) sum = sum + box.minimum_image(s.particles.x[i] - ref);
    const Vec3 step = sum * (1.0 / double(members.size()));
    ref = ref + step;
    if (norm(step) < 1e-9 * s.model.d) break;  // d: the particle diameter
  }
  // Coordinates relative to the centre, for Qhull's conditioning.
  std::vector<double> xyz;
  xyz.reserve(3 * members.size());
  Vec3 fmin{1e300, 1e300, 1e300}, fmax{-1e300, -1e300, -1e300};
  for (std::size_t i : members) {
    const Vec3 d = box.minimum_image(s.particles.x[i] - ref);
    xyz.push_back(d.x);
    xyz.push_back(d.y);
    xyz.push_back(d.z);
    const Vec3 f = box.to_fractional(ref + d);
    for (int k = 0; k < 3; ++k) {
      fmin[k] = std::min(fmin[k], f[k]);
      fmax[k] = std::max(fmax[k], f[k]);
    }
  }
  // Qhull in its reentrant C form: one qhT per call, so grains can run in
  // parallel. Messages go to /dev/null: a flat grain is expected, not an error.
  {
    auto qh = std::make_unique<qhT>();
    FILE* sink = std::fopen("/dev/null", "w");
    qh_zero(qh.get(), sink);
    char flags[] = "qhull";  // default merging (C-0): coplanar facets merged, planes exact to round-off
    const int exitcode = qh_new_qhull(qh.get(), 3, int(members.size()), xyz.data(), False, flags, nullptr, sink);
    if (exitcode == 0) {
      for (facetT* f = qh->facet_list; f && f->next; f = f->next) {
        const double* n = f->normal;
        // n.(x - ref) + offset <= 0  <=>  n.x + (offset - n.ref) <= 0
        out.planes.push_back({n[0], n[1], n[2], f->offset - (n[0] * ref.x + n[1] * ref.y + n[2] * ref.z)});
      }
    }
    qh_freeqhull(qh.get(), !qh_ALL);
    int curlong = 0, totlong = 0;
    qh_memfreeshort(qh.get(), &curlong, &totlong);
    if (sink) std::fclose(sink);
    if (exitcode != 0) {  // coplanar or collinear particles: a hull of zero volume
      out.flat = true;
      out.planes.clear();
      return out;
    }
  }
  if (out.planes.size() < 4) {
    out.flat = true;
    out.planes.clear();
    return out;
  }
  long lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = long(std::floor(fmin[k] * double(g.nb[k])));
    hi[k] = long(std::floor(fmax[k] * double(g.nb[k]))) + 1;
  }
  std::vector<std::uint32_t> all(out.planes.size());
  for (std::uint32_t f = 0; f < all.size(); ++f) all[f] = f;
  classify(g, out.planes, lo, hi, all, out);
  return out;
}

}  // namespace

SolidIndex::SolidIndex(const System& s, double bin_width) : box_(s.box) {
  const double d = s.model.d;
  if (!(d > 0.0) || !std::isfinite(d)) throw std::invalid_argument("packing fraction: model.d must be positive");
  if (!(bin_width > 0.0) || !std::isfinite(bin_width))
    throw std::invalid_argument("packing fraction: bin_width must be positive");
  if (!(box_.lx > 0 && box_.ly > 0 && box_.lz > 0)) throw std::invalid_argument("packing fraction: empty box");
  r2_ = 0.25 * d * d;
  const std::size_t n = s.size();

  // Bins of at least bin_width d in every perpendicular width; the count is
  // capped (a huge, nearly empty box, or a tiny d) at max(2^20, 16 n) by widening them.
  const auto w = box_.perpendicular_widths();
  double nbd[3];
  for (int k = 0; k < 3; ++k) nbd[k] = std::max(1.0, std::floor(w[k] / (bin_width * d)));
  const double cap = std::max(double(1u << 20), 16.0 * double(n));
  const double total = nbd[0] * nbd[1] * nbd[2];
  if (total > cap) {
    const double scale = std::cbrt(cap / total);
    for (double& v : nbd) v = std::max(1.0, std::floor(v * scale));
  }
  Grid g{box_, {long(nbd[0]), long(nbd[1]), long(nbd[2])}};
  for (int k = 0; k < 3; ++k) nb_[k] = std::size_t(g.nb[k]);
  const std::size_t nbins = nb_[0] * nb_[1] * nb_[2];
  std::vector<std::uint8_t> full(nbins, 0);
  std::vector<std::uint32_t> hull_begin, sphere_begin;

  // 1. Grains (id > 0) in increasing id, members in particle order.
  std::map<std::int32_t, std::vector<std::size_t>> grains;
  for (std::size_t i = 0; i < n; ++i)
    if (s.particles.grain[i] > 0) grains[s.particles.grain[i]].push_back(i);
  std::vector<const std::vector<std::size_t>*> members;
  for (const auto& [id, m] : grains) members.push_back(&m);
  std::vector<HullCells> cells(members.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t h = 0; h < members.size(); ++h) cells[h] = hull_cells(s, g, *members[h]);

  // 2. Merge hulls in grain order: full bins first, then the cut bins' entries.
  std::vector<std::uint32_t> count(nbins + 1, 0);
  for (const HullCells& c : cells) {
    (c.flat ? flat_ : hulls_) += 1;
    for (std::size_t b : c.full) full[b] = 1;
  }
  for (const HullCells& c : cells)
    for (const auto& leaf : c.leaves)
      if (!full[leaf.bin]) ++count[leaf.bin];
  hull_begin.assign(nbins + 1, 0);
  for (std::size_t b = 0; b < nbins; ++b) {
    if (std::size_t(hull_begin[b]) + count[b] >= std::size_t(full_flag))
      throw std::length_error("packing fraction: too many hull entries");
    hull_begin[b + 1] = hull_begin[b] + count[b];
  }
  {
    // Entries of a bin are contiguous: place them by a cursor per bin, then
    // lay out their planes in entry order.
    const std::size_t ne = hull_begin[nbins];
    std::vector<std::pair<const HullCells*, const HullCells::Leaf*>> slot(ne);
    std::vector<std::uint32_t> cursor(hull_begin.begin(), hull_begin.end() - 1);
    for (const HullCells& c : cells)
      for (const auto& leaf : c.leaves)
        if (!full[leaf.bin]) slot[cursor[leaf.bin]++] = {&c, &leaf};
    entry_.resize(ne + 1);
    std::size_t np = 0;
    for (const auto& [c, leaf] : slot) np += leaf->planes.size();
    if (np >= (std::size_t(1) << 32)) throw std::length_error("packing fraction: too many hull planes");
    plane_.reserve(np);
    for (std::size_t e = 0; e < ne; ++e) {
      entry_[e] = std::uint32_t(plane_.size());
      const auto& [c, leaf] = slot[e];
      for (std::uint32_t f : leaf->planes) {
        Plane q = c->planes[f];
        q.b += q.nx * leaf->shift.x + q.ny * leaf->shift.y + q.nz * leaf->shift.z;
        plane_.push_back(q);
      }
    }
    entry_[ne] = std::uint32_t(plane_.size());
  }
  cells.clear();

  // 3. Spheres, in every non-full bin their fractional bounding box overlaps.
  const double r = 0.5 * d;
  const double e[3] = {r / w[0], r / w[1], r / w[2]};  // fractional half-extent of a sphere
  auto for_each_bin = [&](std::size_t i, auto&& fn) {
    const Vec3 f = box_.to_fractional(s.particles.x[i]);
    long lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
      lo[k] = long(std::floor((f[k] - e[k]) * double(g.nb[k])));
      hi[k] = long(std::floor((f[k] + e[k]) * double(g.nb[k])));
    }
    for (long c = lo[2]; c <= hi[2]; ++c)
      for (long b = lo[1]; b <= hi[1]; ++b)
        for (long a = lo[0]; a <= hi[0]; ++a) {
          Vec3 shift;
          const std::size_t bin = g.wrapped(a, b, c, &shift);
          if (!full[bin]) fn(bin, s.particles.x[i] - shift);
        }
  };
  std::fill(count.begin(), count.end(), 0);
  for (std::size_t i = 0; i < n; ++i) for_each_bin(i, [&](std::size_t bin, const Vec3&) { ++count[bin]; });
  sphere_begin.assign(nbins + 1, 0);
  for (std::size_t b = 0; b < nbins; ++b) {
    if (std::size_t(sphere_begin[b]) + count[b] >= (std::size_t(1) << 32))
      throw std::length_error("packing fraction: too many sphere entries");
    sphere_begin[b + 1] = sphere_begin[b] + count[b];
  }
  centre_.resize(sphere_begin[nbins]);
  std::vector<std::uint32_t> cursor(sphere_begin.begin(), sphere_begin.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    for_each_bin(i, [&](std::size_t bin, const Vec3& c) { centre_[cursor[bin]++] = c; });

  bin_.resize(nbins + 1);
  for (std::size_t b = 0; b <= nbins; ++b)
    bin_[b] = {sphere_begin[b], hull_begin[b] | (b < nbins && full[b] ? full_flag : 0u)};
  full_bins_ = std::size_t(std::count(full.begin(), full.end(), 1));
}

}  // namespace gp
