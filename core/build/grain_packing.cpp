#include "core/build/grain_packing.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/build/bond_within.hpp"
#include "core/build/rng.hpp"
#include "core/neighbor/contact_list.hpp"

namespace gp {

namespace {

struct Template {
  std::vector<Vec3> offsets;    // particle positions relative to the grain centre
  std::vector<BondPair> bonds;  // i < j within the template
};

// Places every grain: particle k of grain g at scale * centre_g + rot_g offset_k.
void place(System& s, const std::vector<Template>& tpl, const std::vector<std::size_t>& which,
           const std::vector<Vec3>& centres, const std::vector<Rotation>& rot, double scale) {
  std::size_t k = 0;
  for (std::size_t g = 0; g < centres.size(); ++g)
    for (const Vec3& off : tpl[which[g]].offsets) {
      s.particles.x[k] = scale * centres[g] + rot[g](off);
      s.particles.image[k] = {0, 0, 0};
      s.box.wrap(s.particles.x[k], s.particles.image[k]);
      ++k;
    }
}

}  // namespace

System grain_packing(const GrainPackingOptions& o, GrainPackingReport* report) {
  if (o.grains == 0) throw std::invalid_argument("grain packing: need at least one grain");
  const double R = o.radius;
  if (!(R > 0) || !std::isfinite(R)) throw std::invalid_argument("grain packing: radius must be positive");
  const double d = 1.0;  // particle diameter, the unit of length
  BuildRng rng(o.seed);
  const std::uint64_t dem_seed = rng.bits();

  // templates, each from its own seed
  const std::size_t T = std::max<std::size_t>(1, std::min(o.templates, o.grains));
  std::vector<Template> tpl(T);
  double pressure = 0.0;
  std::int64_t steps = 0;
  for (std::size_t t = 0; t < T; ++t) {
    GrainOptions go = o.grain;
    go.radius = R;
    go.seed = rng.bits();
    BuildReport gr;
    const System g = grain(go, &gr);
    tpl[t].offsets = grain_offsets(g);
    tpl[t].bonds = g.bonds.pairs();
    pressure = std::max(pressure, gr.pressure);
    steps += gr.quench_steps;
  }

  // the DEM packing of spheres of diameter D = 2R (computed in units of D);
  // grain particles are centred within R, so grains placed at those centres
  // overlap by up to d and the expansion below, up to (2R + d)/(2R), parts them
  SpherePackingOptions so;
  so.n = o.grains;
  so.seed = dem_seed;
  so.p_target = o.p_target;
  const SpherePacking dem = jammed_sphere_packing(so);
  const double D = 2.0 * R;
  std::vector<Vec3> centres(o.grains);
  for (std::size_t g = 0; g < o.grains; ++g) centres[g] = D * dem.centres[g];

  // orientations and template choice
  std::vector<Rotation> rot(o.grains);
  std::vector<std::size_t> which(o.grains);
  for (std::size_t g = 0; g < o.grains; ++g) {
    double q[4];
    rng.quaternion(q);
    rot[g] = Rotation::from_quaternion(q);
    which[g] = g % T;
  }

  System s;
  std::vector<std::size_t> first(o.grains + 1, 0);  // particles of grain g: [first[g], first[g+1])
  for (std::size_t g = 0; g < o.grains; ++g) first[g + 1] = first[g] + tpl[which[g]].offsets.size();
  for (std::size_t g = 0; g < o.grains; ++g)
    for (std::size_t k = first[g]; k < first[g + 1]; ++k) s.particles.add(std::int64_t(k + 1), {}, std::int32_t(g + 1));
  std::vector<std::size_t> grain_of(first.back()), local_of(first.back());
  for (std::size_t g = 0; g < o.grains; ++g)
    for (std::size_t k = first[g]; k < first[g + 1]; ++k) {
      grain_of[k] = g;
      local_of[k] = k - first[g];
    }

  // expand until no two particles of different grains (or of a grain and its
  // own periodic image) are closer than d
  const double dem_side = D * dem.side;
  double scale = 1.0;
  for (int it = 0;; ++it) {
    if (it > 200) throw std::runtime_error("grain packing: box expansion did not converge");
    s.box = Box::cube(scale * dem_side);
    place(s, tpl, which, centres, rot, scale);
    ContactList near;
    near.cutoff = d;
    near.skin = 0.0;
    near.build(s.particles, nullptr, s.box, false);
    double need = scale;
    for (std::size_t i = 0; i < s.size(); ++i)
      for (std::size_t k = near.offset[i]; k < near.offset[i + 1]; ++k) {
        const ContactEntry& e = near.entries[k];
        const Vec3 shift = s.box.h_times({double(e.ix), double(e.iy), double(e.iz)});
        const Vec3 dx = s.particles.x[e.j] + shift - s.particles.x[i];
        const std::size_t a = grain_of[i], b = grain_of[e.j];
        // vector between the two grain centres this pair is seen through
        const Vec3 dc = dx - rot[b](tpl[which[b]].offsets[local_of[e.j]]) + rot[a](tpl[which[a]].offsets[local_of[i]]);
        const double lc = norm(dc);
        if (lc < 1e-6 * R) continue;  // same grain, same image: an internal pair
        const double r = norm(dx);
        // moving the centres apart by (d - r) along their line separates the pair by about as much
        need = std::max(need, scale * (1.0 + (d * (1.0 + 1e-9) - r) / lc));
      }
    if (need == scale) break;
    scale = need;
  }

  // bonds of each grain, r0 their length in the scene
  std::vector<BondPair> pairs;
  for (std::size_t g = 0; g < o.grains; ++g)
    for (const BondPair& b : tpl[which[g]].bonds) {
      const std::uint32_t i = std::uint32_t(first[g] + b.i), j = std::uint32_t(first[g] + b.j);
      pairs.push_back({i, j, norm(s.box.minimum_image(s.particles.x[j] - s.particles.x[i]))});
    }
  s.bonds = Bonds::from_pairs(s.size(), pairs);
  s.effects = Effects::paper();
  s.contacts.invalidate();
  s.forces_current = false;

  if (report) {
    report->particles = s.size();
    report->bonds = s.bonds.count();
    report->bonds_per_particle = bonds_per_particle(s);
    report->phi = double(o.grains) * (4.0 / 3.0) * M_PI * R * R * R / s.box.volume();
    report->phi_method = "N (4/3) pi R^3 / V (grains as spheres of radius R)";
    report->pressure = pressure;
    report->quench_steps = steps + dem.fire_steps;
    report->dem_phi = dem.phi;
    report->dem_pressure = dem.pressure;
    report->expansion = scale;
    report->grain_particles = double(s.size()) / double(o.grains);
  }
  return s;
}

System grain_packing(std::size_t n_grains, double radius, std::uint64_t seed, GrainPackingReport* report) {
  GrainPackingOptions o;
  o.grains = n_grains;
  o.radius = radius;
  o.seed = seed;
  return grain_packing(o, report);
}

}  // namespace gp
