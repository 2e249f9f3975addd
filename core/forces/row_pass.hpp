#pragma once
// The kernels of one force call that walks every row (each bond twice,
// bond_loop.hpp), then contacts, wall and drag, chosen once per call from
// tables of template instantiations (no branches on effects inside the
// loops). The reference force call (forces.cpp) is these over every block;
// the CPU layer's (core/cpu/forces.cpp) runs the same for its tallied calls
// and the cap r_eq, and their contacts, wall and drag after its bond pass.
#include <array>
#include <cstddef>
#include <stdexcept>
#include <utility>

#include "core/effects/bond_laws.hpp"
#include "core/effects/viscous_drag.hpp"
#include "core/effects/wall_spherical.hpp"
#include "core/forces/bond_loop.hpp"
#include "core/forces/contact_loop.hpp"
#include "core/system/system.hpp"

namespace gp {

namespace row_tables {
using BondKernel = void (*)(const BondLoopArgs&, const Box&, std::size_t, std::size_t, TallySums&);
using ContactKernel = void (*)(const ContactLoopArgs&, const Box&, std::size_t, std::size_t, TallySums&);

// Index: the bond law (bond_laws.hpp) times 16, plus bits damped, tally,
// triclinic, watch.
template <std::size_t... I>
constexpr std::array<BondKernel, sizeof...(I)> make_bond_table(std::index_sequence<I...>) {
  return {&bond_rows<BondLawAt<I / 16>, bool(I & 1), bool(I & 2), bool(I & 4), bool(I & 8)>...};
}
// Index bits: cubic, damped, weighted, tally.
template <std::size_t... I>
constexpr std::array<ContactKernel, sizeof...(I)> make_contact_table(std::index_sequence<I...>) {
  return {&contact_rows<bool(I & 1), bool(I & 2), bool(I & 4), bool(I & 8)>...};
}
inline constexpr auto bond_table = make_bond_table(std::make_index_sequence<16 * bond_law_count>{});
inline constexpr auto contact_table = make_contact_table(std::make_index_sequence<16>{});
}  // namespace row_tables

inline void zero_rows(Vec3* f, std::size_t i0, std::size_t i1) {
  for (std::size_t i = i0; i < i1; ++i) f[i] = {0, 0, 0};
}

struct RowPass {
  System& s;
  row_tables::BondKernel bond_kernel = nullptr;  // null: no bonds
  BondLoopArgs ba{};
  row_tables::ContactKernel contact_kernel = nullptr;
  ContactLoopArgs ca{};
  WallSpherical wall;
  ViscousDrag drag;
  bool watch = false;  // the call raises System::watched_bond_strain
  bool tally = false;  // the call adds its terms to a TallySums

  RowPass(System& system, bool tally_terms)
      : s(system),
        wall{system.model.wall_centre, system.model.wall_radius, system.model.k_wall, system.model.d},
        drag{system.model.drag} {
    Particles& p = s.particles;
    const Model& m = s.model;
    const Effects& fx = s.effects;
    tally = tally_terms;
    watch = s.watch_bond_strain && fx.bonds && !s.bonds.empty();
    if (fx.bonds && !s.bonds.empty()) {
      bond_kernel = row_tables::bond_table[16 * bond_law_index(fx, m) | (fx.damping ? 1 : 0) | (tally ? 2 : 0) |
                                           (s.box.orthogonal() ? 0 : 4) | (watch ? 8 : 0)];
      ba = {p.x.data(),
            p.v.data(),
            p.f.data(),
            s.bonds.offset.data(),
            s.bonds.partner.data(),
            s.bonds.r0.data(),
            s.bonds.e_p.data(),
            s.bonds.activated.data(),
            s.bonds.half_valid() ? s.bonds.half.e_p.data() : nullptr,
            s.bonds.half.slot.data(),
            &s.model,
            PairDamping{m.gamma}};
    }
    if (fx.contacts) {
      if (!s.contacts.valid()) throw std::logic_error("compute_forces: contact list not built");
      contact_kernel = row_tables::contact_table[(fx.contact_cubic ? 1 : 0) | (fx.damping ? 2 : 0) |
                                                 (m.damping_weight ? 4 : 0) | (tally ? 8 : 0)];
      ca = {p.x.data(),
            p.v.data(),
            p.f.data(),
            s.contacts.offset.data(),
            s.contacts.entries.data(),
            ContactHarmonic{m.k_contact},
            ContactCubic{m.k_cubic},
            PairDamping{m.gamma},
            m.d};
    }
  }

  // The bond forces of particles [i0, i1): bonds assign the force (zero
  // without bonds), everything after adds to it.
  void bonds(std::size_t i0, std::size_t i1, TallySums& t) const {
    if (bond_kernel) bond_kernel(ba, s.box, i0, i1, t);
    else zero_rows(s.particles.f.data(), i0, i1);
  }
  // Everything particles [i0, i1) add once their bond forces are in f:
  // contacts, wall, drag.
  void finish(std::size_t i0, std::size_t i1, TallySums& t) const {
    Particles& p = s.particles;
    if (contact_kernel) contact_kernel(ca, s.box, i0, i1, t);
    if (s.effects.wall) {
      if (tally)
        for (std::size_t i = i0; i < i1; ++i) t.e_wall += wall.apply(p.x[i], p.f[i]);
      else
        for (std::size_t i = i0; i < i1; ++i) wall.apply(p.x[i], p.f[i]);
    }
    if (s.effects.drag)
      for (std::size_t i = i0; i < i1; ++i) drag.apply(p.v[i], p.f[i]);
  }
};

}  // namespace gp
