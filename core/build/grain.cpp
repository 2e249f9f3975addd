#include "core/build/grain.hpp"

#include <cmath>
#include <stdexcept>

#include "core/build/bond_within.hpp"

namespace gp {

System grain(const GrainOptions& o, BuildReport* report) {
  const double R = o.radius;
  if (!(R > 0) || !std::isfinite(R)) throw std::invalid_argument("grain: radius must be positive");
  const double cut = o.cut_radius > 0 ? o.cut_radius : R;
  // default: the wall touches the surfaces of particles centred at R, so it
  // smooths the corrugation without compressing the grain (a wall at R would
  // push centres to R - d/2 and raise the core density from 1.23 to 1.6 at R = 4)
  const double wall = o.wall_radius > 0 ? o.wall_radius : R + 0.5;  // units of d (particle diameter 1)

  // (1) the packing the grain is cut from
  AmorphousOptions po = o.packing;
  po.side = std::max(po.side, std::ceil(2.0 * std::max(cut, R) + 4.0));
  po.seed = o.seed;
  BuildReport packing_report;
  System bulk = amorphous_packing(po, &packing_report);

  // (2) the cut, centred in a box of side 2R + 4 d
  System g;
  const double side = 2.0 * std::max(cut, wall) + 4.0;
  g.box = Box::cube(side);
  const Vec3 centre = g.box.centre();
  const Vec3 bulk_centre = bulk.box.centre();
  for (std::size_t i = 0; i < bulk.size(); ++i) {
    const Vec3 rel = bulk.box.minimum_image(bulk.particles.x[i] - bulk_centre);
    if (norm2(rel) <= cut * cut) g.particles.add(std::int64_t(g.size() + 1), centre + rel, 1);
  }
  if (g.size() == 0) throw std::invalid_argument("grain: radius too small, no particle centre inside it");

  // (3) smoothing: contacts between all pairs plus the wall, relaxed by FIRE
  g.effects = Effects{};
  g.effects.contacts = true;
  g.effects.wall = true;
  g.model.wall_centre = centre;
  g.model.wall_radius = wall;
  g.model.k_wall = o.k_wall;
  const FireResult r = fire_minimise(g, o.relax);
  const double P = pressure_now(g);

  // (4) no wall from here on; (5) bonds
  g.effects = Effects{};
  g.model.wall_radius = 0.0;
  bond_within(g, 1.5);
  g.effects = Effects::paper();
  g.forces_current = false;
  for (Vec3& v : g.particles.v) v = {0, 0, 0};
  if (report) {
    report->particles = g.size();
    report->bonds = g.bonds.count();
    report->bonds_per_particle = bonds_per_particle(g);
    report->phi = double(g.size()) * (M_PI / 6.0) / (4.0 / 3.0 * M_PI * R * R * R);
    report->phi_method = "N (pi/6) d^3 / (4/3 pi R^3) (particles in the grain's sphere)";
    report->pressure = P;
    report->quench_steps = packing_report.quench_steps + r.steps;
    report->max_force = r.max_force;
  }
  return g;
}

System grain(double radius, std::uint64_t seed, BuildReport* report) {
  GrainOptions o;
  o.radius = radius;
  o.seed = seed;
  return grain(o, report);
}

std::vector<Vec3> grain_offsets(const System& g) {
  std::vector<Vec3> out(g.size());
  const Vec3 c = g.box.centre();
  for (std::size_t i = 0; i < g.size(); ++i) out[i] = g.box.minimum_image(g.particles.x[i] - c);
  return out;
}

}  // namespace gp
