#pragma once
// The scenes of the domain-decomposition tests (tests/test_domain.cpp),
// built alike by the test and by the program it runs under mpirun
// (tests/mpi/domain_probe.cpp): small, deterministic for their seeds,
// sorted as jobs sort them, each with the integrator that runs it.
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/build/grain_packing.hpp"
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
      if (index[b.i] >= 0 && index[b.j] >= 0)
        pairs.push_back({std::uint32_t(index[b.i]), std::uint32_t(index[b.j]), b.r0});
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
  if (name == "packing") {
    // 8 grains of R = 3 d (the quick start's scene, 1,130 particles, box
    // 12.6 d), eps_p = 0.005, small random velocities, compacted at
    // 5e-3 / tau: the grains meet within the first few hundred steps
    System s = grain_packing(8, 3.0, 1);
    s.model.eps_p = 0.005;
    s.sort_spatially();
    random_velocities(s, 0.05, 2);
    DomainScene d{std::move(s), {}};
    d.integ = compaction(d.system, 5e-3);
    return d;
  }
  if (name == "sheared_long") {
    // a solid of 6^3 cells (864 particles) stretched 8 % along a and bonded
    // afresh (box 9.2 x 8.5 x 8.5 d), sheared at xy 1.5e-2 / tau and
    // compacted at 2e-3 / tau: the width normal to a shrinks below the
    // others (by 10 % at tilt 0.5 ly), so the least-surface grid of 2 ranks
    // changes from 2x1x1 while it runs
    System s = jiggled_fcc(6, 1.0, 0.3, 1.2, 13);
    const double e[6] = {0.08, 0, 0, 0, 0, 0};
    apply_strain(s, e);
    bond_all_within(s, 1.2);
    s.model.eps_p = 0.005;
    s.sort_spatially();
    random_velocities(s, 0.05, 14);
    DomainScene d{std::move(s), {}};
    d.integ = compaction(d.system, 2e-3);
    d.integ.deformation.shear_rate_xy = 1.5e-2;
    return d;
  }
  if (name == "thinning") {
    // a solid of 4^3 cells (256 particles, edge 5.66 d): three sub-boxes
    // along a are 1.89 d thick, just above its communication distance
    // (bonds of up to 1.2 d plus two skins); compacted at 1e-2 / tau, they
    // become thinner than it within a few hundred steps
    DomainScene d{jiggled_fcc(4, 1.0, 0.3, 1.2, 17), {}};
    d.system.model.eps_p = 0.005;
    d.system.sort_spatially();
    random_velocities(d.system, 0.05, 18);
    d.integ = compaction(d.system, 1e-2);
    return d;
  }
  if (name == "threads") {
    // the yielding solid at 13^3 cells (8,788 particles): above
    // parallel_min_particles (core/state/parallel.hpp) on each of 2 ranks,
    // so each rank's kernels run on its threads
    System s = jiggled_fcc(13, 1.0, 0.3, 1.2, 19);
    s.model.eps_p = 0.005;
    s.sort_spatially();
    random_velocities(s, 0.3, 20);
    DomainScene d{std::move(s), {}};
    d.integ = compaction(d.system, 2e-3);
    return d;
  }
  throw std::invalid_argument("no domain scene '" + name + "'");
}

}  // namespace gp::test
