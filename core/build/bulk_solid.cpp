#include "core/build/bulk_solid.hpp"

#include "core/build/bond_within.hpp"

namespace gp {

System bulk_solid(const AmorphousOptions& o, BuildReport* report) {
  System s = amorphous_packing(o, report);
  bond_within(s, 1.5);
  s.effects = Effects::paper();
  s.forces_current = false;
  if (report) {
    report->bonds = s.bonds.count();
    report->bonds_per_particle = bonds_per_particle(s);
  }
  return s;
}

System bulk_solid(double side, std::uint64_t seed, BuildReport* report) {
  AmorphousOptions o;
  o.side = side;
  o.seed = seed;
  return bulk_solid(o, report);
}

}  // namespace gp
