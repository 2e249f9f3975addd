#pragma once
// Harmonic contact repulsion between non-bonded particles closer than d:
// force k_contact (d - r), repulsive when positive; energy k_contact (d - r)^2 / 2.
namespace gp {

struct ContactHarmonic {
  double k;
  double force(double overlap) const { return k * overlap; }
  double energy(double overlap) const { return 0.5 * k * overlap * overlap; }
};

}  // namespace gp
