#pragma once
// Harmonic bond: force k (r - r_eq) along the pair, attractive when positive;
// energy k (r - r_eq)^2 / 2. Units: k in k, lengths in d.
namespace gp {

struct BondHarmonic {
  double k;
  double force(double r, double r_eq) const { return k * (r - r_eq); }
  double energy(double r, double r_eq) const { const double s = r - r_eq; return 0.5 * k * s * s; }
};

}  // namespace gp
