#include "core/build/bond_within.hpp"

#include <stdexcept>
#include <string>
#include <vector>

#include "core/neighbor/contact_list.hpp"
#include "core/system/system.hpp"

namespace gp {

void bond_within(System& s, double cutoff, bool same_grain_only) {
  const auto w = s.box.perpendicular_widths();
  for (int k = 0; k < 3; ++k)
    if (w[k] <= 2.0 * cutoff)
      throw std::invalid_argument("bond_within: box width " + std::to_string(w[k]) +
                                  " d is not larger than twice the cutoff " + std::to_string(cutoff) + " d");
  // every pair within the cutoff, each seen from both ends
  ContactList pairs;
  pairs.cutoff = cutoff;
  pairs.skin = 0.0;
  pairs.build(s.particles, nullptr, s.box);
  const Particles& p = s.particles;
  std::vector<BondPair> out;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t k = pairs.offset[i]; k < pairs.offset[i + 1]; ++k) {
      const ContactEntry& e = pairs.entries[k];
      if (e.j <= i) continue;  // each pair once (j == i: a self image, impossible in a wide box)
      if (same_grain_only && p.grain[i] != p.grain[e.j]) continue;
      const Vec3 d = s.box.minimum_image(p.x[e.j] - p.x[i]);
      out.push_back({std::uint32_t(i), e.j, norm(d)});
    }
  s.bonds = Bonds::from_pairs(p.size(), out);
  s.contacts.invalidate();
  s.forces_current = false;
}

double bonds_per_particle(const System& s) { return s.size() ? 2.0 * double(s.bonds.count()) / double(s.size()) : 0.0; }

}  // namespace gp
