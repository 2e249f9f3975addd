#include "core/state/bonds.hpp"

#include <algorithm>
#include <atomic>
#include <numeric>
#include <stdexcept>
#include <string>

#include "core/state/vec3.hpp"

namespace gp {

Bonds Bonds::from_pairs(std::size_t n, const std::vector<BondPair>& pairs) {
  Bonds b;
  b.offset.assign(n + 1, 0);
  for (const BondPair& p : pairs) {
    if (p.i == p.j || p.i >= n || p.j >= n)
      throw std::invalid_argument("bond joins a particle to itself or to a missing particle");
    ++b.offset[p.i + 1];
    ++b.offset[p.j + 1];
  }
  std::partial_sum(b.offset.begin(), b.offset.end(), b.offset.begin());
  const std::size_t m = b.offset[n];
  b.partner.resize(m);
  b.r0.resize(m);
  b.e_p.resize(m);
  b.activated.resize(m);
  std::vector<std::uint32_t> fill(b.offset.begin(), b.offset.end() - 1);
  auto put = [&](std::uint32_t from, std::uint32_t to, const BondPair& p) {
    const std::uint32_t k = fill[from]++;
    b.partner[k] = to;
    b.r0[k] = p.r0;
    b.e_p[k] = p.e_p;
    b.activated[k] = p.activated;
  };
  for (const BondPair& p : pairs) {
    put(p.i, p.j, p);
    put(p.j, p.i, p);
  }
  // Sort each row by partner: canonical order, and neighbours close in memory.
  std::vector<std::uint32_t> idx;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t lo = b.offset[i], hi = b.offset[i + 1];
    idx.resize(hi - lo);
    std::iota(idx.begin(), idx.end(), lo);
    std::sort(idx.begin(), idx.end(), [&](auto x, auto y) { return b.partner[x] < b.partner[y]; });
    for (std::uint32_t k = lo + 1; k < hi; ++k)
      if (b.partner[idx[k - lo]] == b.partner[idx[k - lo - 1]]) throw std::invalid_argument("duplicate bond");
    auto reorder = [&](auto& arr) {
      std::vector<std::decay_t<decltype(arr[0])>> tmp(hi - lo);
      for (std::uint32_t k = lo; k < hi; ++k) tmp[k - lo] = arr[idx[k - lo]];
      std::copy(tmp.begin(), tmp.end(), arr.begin() + lo);
    };
    reorder(b.partner);
    reorder(b.r0);
    reorder(b.e_p);
    reorder(b.activated);
  }
  b.derive_half();
  return b;
}

void Bonds::derive_half() {
  const std::size_t n = offset.empty() ? 0 : offset.size() - 1;
  BondHalfList& h = half;
  h = BondHalfList{};
  h.first.assign(n + 1, 0);
  h.split.resize(n);
  h.slot.assign(partner.size(), 0);
  static_assert(sizeof(Vec3) == BondHalfList::record, "BondHalfList::ends: a Vec3 is three doubles");
  if (n > BondHalfList::max_particles)
    throw std::length_error("bonds: " + std::to_string(n) + " particles, more than the " +
                            std::to_string(BondHalfList::max_particles) + " the bond pass can address");
  const std::size_t nb = count();
  h.ends.reserve(nb);
  h.upper.reserve(nb);
  h.lower.resize(nb);
  h.r0.reserve(nb);
  h.e_p.reserve(nb);
  for (std::size_t i = 0; i < n; ++i) {
    h.first[i] = std::uint32_t(h.size());
    std::uint32_t k = offset[i];
    while (k < offset[i + 1] && partner[k] < i) ++k;
    h.split[i] = k;
    for (; k < offset[i + 1]; ++k) {
      h.slot[k] = std::uint32_t(h.size());
      h.ends.push_back(BondHalfList::encode(std::uint32_t(i), partner[k]));
      h.upper.push_back(k);
      h.r0.push_back(r0[k]);
      h.e_p.push_back(e_p[k]);
    }
  }
  h.first[n] = std::uint32_t(h.size());
  static std::atomic<std::uint64_t> derivations{0};
  h.generation = ++derivations;
  // the lower copies: entry k of row i with partner j < i is the bond whose
  // upper entry in row j has partner i (rows are sorted)
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t k = offset[i]; k < h.split[i]; ++k) {
      const std::uint32_t j = partner[k];
      const auto lo = partner.begin() + h.split[j], hi = partner.begin() + offset[j + 1];
      const auto it = std::lower_bound(lo, hi, std::uint32_t(i));
      const std::uint32_t b = h.first[j] + std::uint32_t(it - lo);
      h.slot[k] = b;
      h.lower[b] = k;
    }
}

std::vector<BondPair> Bonds::pairs() const {
  std::vector<BondPair> out;
  out.reserve(count());
  const std::size_t n = offset.empty() ? 0 : offset.size() - 1;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = offset[i]; k < offset[i + 1]; ++k)
      if (partner[k] > i) out.push_back({std::uint32_t(i), partner[k], r0[k], e_p[k], activated[k] != 0});
  return out;
}

void Bonds::permute(const std::vector<std::size_t>& order) {
  const std::size_t n = order.size();
  std::vector<std::uint32_t> new_index(n);
  for (std::size_t k = 0; k < n; ++k) new_index[order[k]] = std::uint32_t(k);
  std::vector<BondPair> ps = pairs();
  for (BondPair& p : ps) {
    p.i = new_index[p.i];
    p.j = new_index[p.j];
  }
  *this = from_pairs(n, ps);
}

CrossBonds Bonds::cross(std::size_t lo, std::size_t hi) const {
  CrossBonds c;
  c.lo = lo;
  c.hi = hi;
  c.generation = half.generation;
  for (std::size_t i = lo; i < hi; ++i)
    for (std::uint32_t k = offset[i]; k < offset[i + 1] && partner[k] < lo; ++k) {
      c.ends.push_back(BondHalfList::encode(std::uint32_t(i), partner[k]));
      c.r0.push_back(r0[k]);
      c.entry.push_back(k);
    }
  return c;
}

std::size_t Bonds::count_activated() const {
  std::size_t c = 0;
  for (std::uint8_t a : activated) c += a;
  return c / 2;
}

bool Bonds::bonded(std::size_t i, std::size_t j) const {
  auto b = partner.begin() + offset[i], e = partner.begin() + offset[i + 1];
  return std::binary_search(b, e, std::uint32_t(j));
}

}  // namespace gp
