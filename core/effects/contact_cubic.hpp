#pragma once
// Anharmonic contact term k_cubic (d - r)^3 (paper: 50 k/d^2), which keeps
// overlaps from approaching d at very high pressure; energy k_cubic (d - r)^4 / 4.
namespace gp {

struct ContactCubic {
  double k_cubic;
  double force(double overlap) const { return k_cubic * overlap * overlap * overlap; }
  double energy(double overlap) const {
    const double o2 = overlap * overlap;
    return 0.25 * k_cubic * o2 * o2;
  }
};

}  // namespace gp
