#include "core/forces/forces.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <stdexcept>
#include <vector>

#include "core/effects/viscous_drag.hpp"
#include "core/effects/wall_spherical.hpp"
#include "core/forces/bond_half.hpp"
#include "core/forces/bond_loop.hpp"
#include "core/forces/contact_loop.hpp"
#include "core/state/parallel.hpp"
#include "core/state/system.hpp"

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

namespace {

using BondKernel = void (*)(const BondLoopArgs&, const Box&, std::size_t, std::size_t, ForceTally&);
using ContactKernel = void (*)(const ContactLoopArgs&, const Box&, std::size_t, std::size_t, ForceTally&);

// Index bits: plastic rule (two: none, clamp, screened; 3 is unused and
// maps to screened), damped, tally, triclinic, watch.
constexpr PlasticRule rule_of(std::size_t i) {
  return (i & 3) == 0 ? PlasticRule::none : (i & 3) == 1 ? PlasticRule::clamp : PlasticRule::screened;
}
template <std::size_t... I>
constexpr std::array<BondKernel, sizeof...(I)> make_bond_table(std::index_sequence<I...>) {
  return {&bond_rows<rule_of(I), bool(I & 4), bool(I & 8), bool(I & 16), bool(I & 32)>...};
}
// Index bits: cubic, damped, weighted, tally.
template <std::size_t... I>
constexpr std::array<ContactKernel, sizeof...(I)> make_contact_table(std::index_sequence<I...>) {
  return {&contact_rows<bool(I & 1), bool(I & 2), bool(I & 4), bool(I & 8)>...};
}
constexpr auto bond_table = make_bond_table(std::make_index_sequence<64>{});
using HalfKernel = void (*)(const BondHalfArgs&, const Box&, std::size_t, std::size_t, ForceTally&);
// Index bits: clamp (else elastic), damped, triclinic, watch.
template <std::size_t... I>
constexpr std::array<HalfKernel, sizeof...(I)> make_half_table(std::index_sequence<I...>) {
  return {&bond_half_forces<(I & 1) ? PlasticRule::clamp : PlasticRule::none, bool(I & 2), bool(I & 4),
                            bool(I & 8)>...};
}
constexpr auto half_table = make_half_table(std::make_index_sequence<16>{});
constexpr auto contact_table = make_contact_table(std::make_index_sequence<16>{});

void zero_rows(Vec3* f, std::size_t i0, std::size_t i1) {
  for (std::size_t i = i0; i < i1; ++i) f[i] = {0, 0, 0};
}

}  // namespace

ForceTally compute_forces(System& s, bool tally, BondPath path) {
  Particles& p = s.particles;
  const Model& m = s.model;
  const Effects& fx = s.effects;
  const std::size_t n = p.size();
  const std::size_t nblocks = (n + force_block_size - 1) / force_block_size;

  BondKernel bond_kernel = nullptr;
  BondLoopArgs ba{};
  const bool watch = s.watch_bond_strain && fx.bonds && !s.bonds.empty();
  if (fx.bonds && !s.bonds.empty()) {
    const std::size_t rule = !fx.plasticity ? 0 : m.cap == PlasticCap::r0 ? 1 : 2;
    bond_kernel = bond_table[rule | (fx.damping ? 4 : 0) | (tally ? 8 : 0) | (s.box.orthogonal() ? 0 : 16) |
                             (watch ? 32 : 0)];
    ba = {p.x.data(), p.v.data(), p.f.data(), s.bonds.offset.data(), s.bonds.partner.data(),
          s.bonds.r0.data(), s.bonds.e_p.data(), s.bonds.activated.data(),
          s.bonds.half_valid() ? s.bonds.half.e_p.data() : nullptr, s.bonds.half.slot.data(),
          BondHarmonic{m.k}, BondPlastic{m.eps_p, m.cap}, PairDamping{m.gamma}};
  }
  // Force calls that tally nothing compute each bond once (bond_half.hpp,
  // the same bits); the tallied ones, and the cap r_eq, walk full rows.
  HalfKernel half_kernel = nullptr;
  BondHalfArgs ha{};
  std::vector<std::uint8_t> held;  // per particle: summed after the barrier (bond_half.hpp)
  std::vector<std::vector<std::size_t>> held_lists(static_cast<std::size_t>(omp_get_max_threads()));
  std::vector<std::size_t> all_held;
  const BondHalfList& hl = s.bonds.half;
  if (bond_kernel && !tally && path == BondPath::once && (!fx.plasticity || m.cap == PlasticCap::r0) &&
      s.bonds.half_valid()) {
    half_kernel = half_table[(fx.plasticity ? 1 : 0) | (fx.damping ? 2 : 0) | (s.box.orthogonal() ? 0 : 4) |
                             (watch ? 8 : 0)];
    s.bond_force.resize(s.bonds.count());
    held.resize(n);
    ha = {p.x.data(), p.v.data(), hl.first.data(), hl.j.data(), hl.upper.data(), hl.lower.data(), hl.r0.data(),
          s.bonds.e_p.data(), s.bonds.half.e_p.data(), s.bonds.activated.data(), p.f.data(), s.bond_force.data(),
          held.data(), 0, 0, false,
          BondHarmonic{m.k}, BondPlastic{m.eps_p, m.cap}, PairDamping{m.gamma}};
  }
  ContactKernel contact_kernel = nullptr;
  ContactLoopArgs ca{};
  if (fx.contacts) {
    if (!s.contacts.valid()) throw std::logic_error("compute_forces: contact list not built");
    contact_kernel = contact_table[(fx.contact_cubic ? 1 : 0) | (fx.damping ? 2 : 0) |
                                   (m.damping_weight ? 4 : 0) | (tally ? 8 : 0)];
    ca = {p.x.data(), p.v.data(), p.f.data(), s.contacts.offset.data(), s.contacts.entries.data(),
          ContactHarmonic{m.k_contact}, ContactCubic{m.k_cubic}, PairDamping{m.gamma}, m.d};
  }
  const WallSpherical wall{m.wall_centre, m.wall_radius, m.k_wall, m.d};
  const ViscousDrag drag{m.drag};

  const bool per_block = tally || watch;
  std::vector<ForceTally> blocks(per_block ? nblocks : 0);
  // Everything particles [i0, i1) add once their bond forces are in f:
  // contacts, wall, drag.
  auto finish_range = [&](std::size_t i0, std::size_t i1, ForceTally& t) {
    if (contact_kernel) contact_kernel(ca, s.box, i0, i1, t);
    if (fx.wall)
      for (std::size_t i = i0; i < i1; ++i) t.e_wall += wall.apply(p.x[i], p.f[i]);
    if (fx.drag)
      for (std::size_t i = i0; i < i1; ++i) drag.apply(p.v[i], p.f[i]);
  };
#pragma omp parallel if (n >= parallel_min_particles)
  {
    ForceTally scratch;
    if (half_kernel) {
      // Each thread sweeps a contiguous range of blocks, adding each bond's
      // force to both ends as it goes (bond_half.hpp); a particle with a
      // partner below the range is held and summed from fb after the
      // barrier. A block's contacts, wall and drag follow its sweep.
      const std::size_t nt = std::size_t(omp_get_num_threads()), t = std::size_t(omp_get_thread_num());
      const std::size_t lo = nblocks * t / nt, hi = nblocks * (t + 1) / nt;
      BondHalfArgs my = ha;
      my.own_lo = lo * force_block_size;
      my.own_hi = std::min(n, hi * force_block_size);
      std::vector<std::size_t> held_list;
      // rows are sorted, so a row's first partner is its lowest
      for (std::size_t i = my.own_lo; i < my.own_hi; ++i) {
        const std::uint32_t k = s.bonds.offset[i];
        const bool h = k != s.bonds.offset[i + 1] && s.bonds.partner[k] < my.own_lo;
        held[i] = h;
        if (h) held_list.push_back(i);
        p.f[i] = {0, 0, 0};
      }
      my.all_own = my.own_lo == 0 && my.own_hi == n && held_list.empty();
      for (std::size_t b = lo; b < hi; ++b) {
        const std::size_t i0 = b * force_block_size;
        const std::size_t i1 = std::min(n, i0 + force_block_size);
        ForceTally& tb = per_block ? blocks[b] : scratch;
        half_kernel(my, s.box, i0, i1, tb);
        std::size_t run = i0;
        for (std::size_t i = i0; i < i1; ++i) {
          if (!held[i]) continue;
          if (run < i) finish_range(run, i, tb);
          run = i + 1;
        }
        if (run < i1) finish_range(run, i1, tb);
      }
      held_lists[t] = std::move(held_list);
#pragma omp barrier
      // the held particles of all threads, shared out evenly (they need only
      // fb and write only their own f; their tallies are not wanted here)
#pragma omp single
      for (std::vector<std::size_t>& l : held_lists) all_held.insert(all_held.end(), l.begin(), l.end());
#pragma omp for schedule(static)
      for (std::size_t q = 0; q < all_held.size(); ++q) {
        const std::size_t i = all_held[q];
        bond_half_sums(s.bond_force.data(), s.bonds.offset.data(), hl.split.data(), hl.slot.data(), p.f.data(), i,
                       i + 1);
        finish_range(i, i + 1, scratch);
      }
    } else {
#pragma omp for schedule(static)
      for (std::size_t b = 0; b < nblocks; ++b) {
        const std::size_t i0 = b * force_block_size;
        const std::size_t i1 = std::min(n, i0 + force_block_size);
        ForceTally& t = per_block ? blocks[b] : scratch;
        // bonds assign the force, everything after adds to it
        if (bond_kernel) bond_kernel(ba, s.box, i0, i1, t);
        else zero_rows(p.f.data(), i0, i1);
        finish_range(i0, i1, t);
      }
    }
  }
  if (!per_block) return ForceTally{};
  const ForceTally sum = sum_tallies(blocks.data(), nblocks);
  if (watch) s.watched_bond_strain = std::max(s.watched_bond_strain, sum.max_bond_strain);
  return tally ? sum : ForceTally{};
}

}  // namespace gp
