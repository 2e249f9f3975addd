#pragma once
// What a force call adds up besides the forces: energies per term, the pair
// virial and counts. Summed per fixed block of particles, then over blocks
// in block order with Neumaier's compensated sum, so the totals do not
// depend on the thread count and near jamming, where bond forces of both
// signs cancel, the pressure keeps its digits.
#include <cstdint>

#include "core/state/vec3.hpp"

namespace gp {

// Neumaier's compensated summation: error O(eps) independent of the count.
struct CompensatedSum {
  double sum = 0.0, comp = 0.0;
  void add(double x) {
    const double t = sum + x;
    if (__builtin_fabs(sum) >= __builtin_fabs(x)) comp += (sum - t) + x;
    else comp += (x - t) + sum;
    sum = t;
  }
  double value() const { return sum + comp; }
};

struct ForceTally {
  double e_bond = 0.0;     // elastic energy of bonds, units k d^2
  double e_contact = 0.0;  // energy of contacts (harmonic + cubic)
  double e_wall = 0.0;     // energy of the spherical wall
  Sym6 virial;             // sum over pairs of r_ij (x) f_ij, units k d^2
  std::uint64_t contact_entries = 0;  // 2 x pairs closer than d
  std::uint64_t yield_entries = 0;    // 2 x bonds whose e_p moved in this call
  double max_bond_strain = 0.0;       // largest |r - r0|/r0 of the call (System::watch_bond_strain only)

  std::uint64_t contacts() const { return contact_entries / 2; }
};

// Sums block tallies in order.
ForceTally sum_tallies(const ForceTally* blocks, std::size_t n);

}  // namespace gp
