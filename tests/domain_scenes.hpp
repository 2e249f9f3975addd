#pragma once
// The scenes of the domain-decomposition tests (tests/test_domain.cpp),
// built alike by the test and by the program it runs under mpirun
// (tests/mpi/domain_probe.cpp): small, deterministic for their seeds,
// sorted as jobs sort them, each with the integrator that runs it.
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "scenes.hpp"

namespace gp::test {

struct DomainScene {
  System system;
  Integrator integ;
};

// A jiggled FCC solid of 8^3 cells (2,048 particles, edge 11.3 d), bonds
// within 1.2 d, the paper's effects with eps_p = 0.005, compacted at
// 2e-3 / tau, from random velocities of up to 0.15 d / tau per component
// (the contact list is rebuilt every few tens of steps): bonds yield
// within the first hundred steps.
inline System yielding_solid(std::uint64_t seed) {
  System s = jiggled_fcc(8, 1.0, 0.3, 1.2, seed);
  s.model.eps_p = 0.005;
  s.sort_spatially();
  random_velocities(s, 0.3, seed + 1);
  return s;
}

// A force tally as doubles, appended to `out`: energies, virial, the two
// counts (exact in a double below 2^53), the largest bond strain.
inline constexpr std::size_t tally_words = 12;
inline void put_tally(const ForceTally& t, std::vector<double>& out) {
  out.insert(out.end(), {t.e_bond, t.e_contact, t.e_wall});
  out.insert(out.end(), t.virial.v, t.virial.v + 6);
  out.insert(out.end(), {double(t.contact_entries), double(t.yield_entries), t.max_bond_strain});
}

inline DomainScene domain_scene(const std::string& name) {
  if (name == "solid") {
    // compaction of a yielding bulk solid
    DomainScene d{yielding_solid(3), {}};
    d.integ = compaction(d.system, 2e-3);
    return d;
  }
  if (name == "tilted") {
    // the solid sheared to a tilted box (xy = 0.45 lx, xz = 0.1 lx), bonded
    // afresh there, sheared on at 4e-3 / tau (its tilt flips within 300
    // steps) and compacted
    System s = jiggled_fcc(8, 1.0, 0.3, 1.2, 5);
    const double e[6] = {0, 0, 0, 0.45, 0.1, 0};
    apply_strain(s, e);
    bond_all_within(s, 1.2);
    s.model.eps_p = 0.005;
    s.sort_spatially();
    random_velocities(s, 0.02, 6);
    DomainScene d{std::move(s), {}};
    d.integ = compaction(d.system, 1e-3);
    d.integ.deformation.shear_rate_xy = 4e-3;
    return d;
  }
  if (name == "drifting") {
    // a bonded gas moving as a whole at (0.3, 0.2, 0.25) d / tau: in 300
    // steps each particle travels 9 x 6 x 7.5 d of the 12 d box, across
    // several sub-boxes; its non-affine displacements tracked
    System s = bonded_gas(700, 12.0, 11);
    for (Vec3& v : s.particles.v) v += Vec3{0.3, 0.2, 0.25};
    s.nonaffine.assign(s.size(), Vec3{});  // tracked: it migrates with its particle
    Integrator integ;
    integ.dt = 0.1;
    return {std::move(s), integ};
  }
  if (name == "half_empty") {
    // the solid with the particles of fractional x >= 0.45 removed: with
    // four sub-boxes along a, the last two hold no particle
    System full = yielding_solid(7);
    System s;
    s.box = full.box;
    s.model = full.model;
    s.effects = full.effects;
    std::vector<std::int64_t> index(full.size(), -1);
    for (std::size_t i = 0; i < full.size(); ++i)
      if (full.box.to_fractional(full.particles.x[i]).x < 0.45) {
        index[i] = std::int64_t(s.size());
        s.particles.add(full.particles.id[i], full.particles.x[i]);
        s.particles.v.back() = full.particles.v[i];
      }
    std::vector<BondPair> pairs;
    for (const BondPair& b : full.bonds.pairs())
      if (index[b.i] >= 0 && index[b.j] >= 0) pairs.push_back({std::uint32_t(index[b.i]), std::uint32_t(index[b.j]), b.r0});
    s.bonds = Bonds::from_pairs(s.size(), pairs);
    DomainScene d{std::move(s), {}};
    d.integ = compaction(d.system, 2e-3);
    return d;
  }
  if (name == "tearing") {
    // one bond across the middle of a 12 d box, its ends flying apart at
    // 1 d / tau, undamped, yielding at once (eps_p = 1e-3): it outgrows the
    // communication distance (1 d + two skins) within a few tens of steps
    System s;
    s.box = Box::cube(12.0);
    s.particles.add(1, {5.5, 6.0, 6.0});
    s.particles.add(2, {6.5, 6.0, 6.0});
    s.particles.v[0] = {-0.5, 0, 0};
    s.particles.v[1] = {0.5, 0, 0};
    s.bonds = Bonds::from_pairs(2, {BondPair{0, 1, 1.0}});
    s.effects = Effects::paper();
    s.model.eps_p = 1e-3;
    s.model.gamma = 0.0;
    Integrator integ;
    integ.dt = 0.1;
    return {std::move(s), integ};
  }
  throw std::invalid_argument("no domain scene '" + name + "'");
}

}  // namespace gp::test
