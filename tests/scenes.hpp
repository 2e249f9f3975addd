#pragma once
// Small hand-made scenes for tests: lattices, random gases, bonds within a
// cutoff by brute force. Deterministic for a seed (no implementation-defined
// distributions).
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "core/integrate/velocity_verlet.hpp"
#include "core/system/system.hpp"

namespace gp::test {

// Uniform double in [0, 1) from the 53 high bits.
inline double uniform(std::mt19937_64& g) { return double(g() >> 11) * 0x1.0p-53; }

// Simple cubic lattice of n^3 particles with spacing a in a periodic cube.
inline System cubic_lattice(int n, double a) {
  System s;
  s.box = Box::cube(n * a);
  std::int64_t id = 1;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) s.particles.add(id++, {(x + 0.5) * a, (y + 0.5) * a, (z + 0.5) * a});
  return s;
}

// N particles uniformly at random in the box.
inline System random_gas(std::size_t n, const Box& box, std::uint64_t seed) {
  System s;
  s.box = box;
  std::mt19937_64 g(seed);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 f{uniform(g), uniform(g), uniform(g)};
    s.particles.add(std::int64_t(i + 1), box.to_cartesian(f));
  }
  return s;
}

inline void jiggle(System& s, double amplitude, std::uint64_t seed) {
  std::mt19937_64 g(seed);
  for (Vec3& x : s.particles.x) x += amplitude * Vec3{uniform(g) - 0.5, uniform(g) - 0.5, uniform(g) - 0.5};
}

inline void random_velocities(System& s, double amplitude, std::uint64_t seed) {
  std::mt19937_64 g(seed);
  for (Vec3& v : s.particles.v) v = amplitude * Vec3{uniform(g) - 0.5, uniform(g) - 0.5, uniform(g) - 0.5};
}

// Bonds between all pairs closer than `cutoff` (minimum image, brute force),
// r0 = their current length.
inline void bond_all_within(System& s, double cutoff) {
  std::vector<BondPair> pairs;
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double r = norm(s.box.minimum_image(s.particles.x[j] - s.particles.x[i]));
      if (r < cutoff) pairs.push_back({std::uint32_t(i), std::uint32_t(j), r});
    }
  s.bonds = Bonds::from_pairs(n, pairs);
}

// FCC lattice of n^3 cubic cells, nearest-neighbour distance a, jiggled by
// up to +-amp/2 per coordinate, bonded within `cutoff`, r0 = the built
// lengths, the paper's effects: a stress-free disordered solid.
inline System jiggled_fcc(int n, double a, double amp, double cutoff, std::uint64_t seed) {
  const double c = a * std::sqrt(2.0);
  System s;
  s.box = Box::cube(n * c);
  const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  std::mt19937_64 g(seed);
  std::int64_t id = 1;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        for (const Vec3& b : basis) {
          Vec3 p{(x + b.x + 0.25) * c, (y + b.y + 0.25) * c, (z + b.z + 0.25) * c};
          if (amp > 0) p += amp * Vec3{uniform(g) - 0.5, uniform(g) - 0.5, uniform(g) - 0.5};
          s.particles.add(id++, p);
        }
  bond_all_within(s, cutoff);
  s.effects = Effects::paper();
  return s;
}

// A bonded gas for the step-path tests: n random particles in a cube of
// edge `side`, every pair within 1.2 d bonded, the paper's effects with
// eps_p 0.05, sorted as jobs sort it, small random velocities (seeds
// `seed` and seed + 1).
inline System bonded_gas(std::size_t n, double side, std::uint64_t seed) {
  System s = random_gas(n, Box::cube(side), seed);
  bond_all_within(s, 1.2);
  s.effects = Effects::paper();
  s.model.eps_p = 0.05;
  s.sort_spatially();
  random_velocities(s, 0.05, seed + 1);
  return s;
}

inline double total_energy_tally(const System& s, double e_bond, double e_contact, double e_wall) {
  double ke = 0;
  for (const Vec3& v : s.particles.v) ke += 0.5 * s.model.mass * norm2(v);
  return ke + e_bond + e_contact + e_wall;
}

// Isotropic compaction at a constant per-edge true strain rate from the
// system's current box and time, dt = 0.1 tau (the paper's).
inline Integrator compaction(const System& s, double rate) {
  Integrator integ;
  integ.dt = 0.1;
  integ.deformation.reference = s.box;
  integ.deformation.t_reference = s.time;
  integ.deformation.compaction = StrainSchedule::constant(rate);
  return integ;
}

}  // namespace gp::test
