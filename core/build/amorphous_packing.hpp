#pragma once
// The amorphous solid grains are cut from: a random packing of particles of
// diameter d just above jamming (DESIGN.md, "The model"). Random insertion at
// the target number density 1.23 / d^3 (phi = 1.23 pi/6 = 0.644), then a
// quench with the harmonic repulsion k (d - r) between all pairs until the
// forces (FIRE) or the kinetic energy (damped dynamics with viscous drag) are
// gone; velocities zeroed. No bonds yet (see bond_within).
#include <cstdint>

#include "core/build/build_report.hpp"
#include "core/build/fire.hpp"
#include "core/build/rng.hpp"
#include "core/system/system.hpp"

namespace gp {

enum class QuenchMethod {
  fire,    // FIRE minimiser: the default, tens of times fewer force calls
  damped,  // velocity Verlet dt = 0.1 tau with drag -c v, as DESIGN's LAMMPS protocol
};

struct AmorphousOptions {
  double side = 10.0;            // cube edge L, units of d (periodic)
  double number_density = 1.23;  // particles per d^3: N = round(density L^3)
  std::uint64_t seed = 1;
  QuenchMethod method = QuenchMethod::fire;
  // FIRE stops when every |f_i| < 1e-4 k d. Tighter costs far more (side
  // 12 d: 1,080 steps at 1e-4, 12,873 at 1e-6, 15,381 at 1e-10) for the same
  // structure (bonds per particle 14.99 vs 14.96), and leaves a residual
  // pressure of 4e-3 k/d, near the 6e-3 of DESIGN's damped LAMMPS quench
  // (2.3e-3 at 1e-10). The bonded solid is stress-free at any tolerance:
  // every pair within 1.5 d becomes a bond with r0 its built length.
  FireOptions fire = [] {
    FireOptions f;
    f.f_tol = 1e-4;
    return f;
  }();
  // Damped quench: drag coefficient (m/tau), stop when KE/N < ke_tol (k d^2),
  // error after max_steps (dt = 0.1 tau).
  double drag = 0.5;
  double ke_tol = 1e-12;
  std::int64_t max_steps = 5'000'000;
};

// Returns the quenched packing: cubic periodic box [0, L)^3, ids 1..N, grain
// 0, zero velocities, effects = contacts only (what it was quenched with).
System amorphous_packing(const AmorphousOptions& o, BuildReport* report = nullptr);

// Particles placed uniformly at random in the box (no quench), ids 1..n.
void insert_random(System& s, std::size_t n, BuildRng& rng);

// Relaxes with the system's own effects (contacts, maybe the wall) by the
// chosen method; returns steps taken. Throws std::runtime_error on no convergence.
std::int64_t quench(System& s, const AmorphousOptions& o, double* max_force = nullptr);

// Pressure of the current state (virial + kinetic)/V, units k/d.
double pressure_now(System& s);

}  // namespace gp
