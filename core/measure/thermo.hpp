#pragma once
// Observables of one state: stress tensor (virial + kinetic), pressure,
// energies, contacts and bond-strain extremes, as printed in thermo tables
// and stored in time series.
#include <cstdint>

#include "core/forces/tally.hpp"

namespace gp {

struct System;

// Effective modulus of the Hertz force, E_eff = 3K(1 - 2nu)/(2 - 2nu^2)
// (paper Sec. 3.1), with the grain material's K = 1.24 k/d and nu = 1/4.
inline constexpr double e_eff(double K = 1.24, double nu = 0.25) {
  return 3.0 * K * (1.0 - 2.0 * nu) / (2.0 - 2.0 * nu * nu);
}

struct Thermo {
  std::int64_t step = 0;
  double time = 0.0;       // tau
  double volume = 0.0;     // d^3
  double pressure = 0.0;   // k/d, trace(stress)/3
  Sym6 stress;             // (sum m v v + virial)/V, LAMMPS's pressure tensor, positive in compression
  double e_kinetic = 0.0;  // k d^2
  double e_bond = 0.0;
  double e_contact = 0.0;
  double e_wall = 0.0;
  std::uint64_t contacts = 0;  // non-bonded pairs closer than d
  double frac_plastic = 0.0;   // fraction of bonds plastically activated
  double max_strain = 0.0;     // max |r - r0|/r0 over bonds
};

// `tally` must be the tally of the force call of the current state.
Thermo measure_thermo(const System& s, const ForceTally& tally);

// Kinetic tensor sum m v (x) v, summed deterministically.
Sym6 kinetic_tensor(const System& s);
// max |r - r0| / r0 over bonds (0 without bonds).
double max_bond_strain(const System& s);

}  // namespace gp
