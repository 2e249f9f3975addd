#pragma once
// Pair damping Gamma rdot along the pair, rdot = r_hat . (v_j - v_i) the rate
// of change of the distance; the velocities are those the force call sees
// (half-step velocities in velocity Verlet, as in LAMMPS). On contacts the
// term is optionally weighted by w = 1 - (r/d)^8 (LAMMPS anharmonic yes), so
// it vanishes smoothly where the contact ends. No energy: it only dissipates.
namespace gp {

struct PairDamping {
  double gamma;
  double force(double rdot) const { return gamma * rdot; }
  static double weight(double r, double d) {
    double s = r / d;
    s *= s;
    s *= s;
    s *= s;  // (r/d)^8
    return 1.0 - s;
  }
};

}  // namespace gp
