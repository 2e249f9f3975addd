#pragma once
// Parameters of the bonded particle model. Units: particle diameter d = 1,
// mass m = 1, bond stiffness k = 1, time tau = sqrt(m/k). Defaults are the
// paper's values (Clemmer & Lechman, Sec. 2).
#include "core/state/vec3.hpp"

namespace gp {

// Which strain the plastic cap bounds.
enum class PlasticCap {
  r0,    // |e - e_p| <= eps_p with e = (r - r0)/r0: LAMMPS bpm/spring/plastic, which made the paper's data
  r_eq,  // |(r - r_eq)/r_eq| <= eps_p: the paper's wording
};

struct Model {
  double k = 1.0;              // bond stiffness k, units k
  double k_contact = 1.0;      // harmonic contact stiffness, units k (paper: k)
  double k_cubic = 50.0;       // cubic contact coefficient, units k/d^2 (paper: 50)
  double gamma = 1.0;          // pair damping Gamma, units sqrt(k m) (paper: sqrt(k m))
  bool damping_weight = true;  // contact damping times w = 1 - (r/d)^8 (LAMMPS anharmonic yes)
  double d = 1.0;              // particle diameter = contact range, units d
  double mass = 1.0;           // particle mass, units m
  double eps_p = 1.0;          // plastic yield strain (1.0: never reached, the elastic limit)
  PlasticCap cap = PlasticCap::r0;
  double drag = 0.0;          // viscous drag -drag v on every particle, units sqrt(k m)/d... (m/tau)
  Vec3 wall_centre{0, 0, 0};  // spherical wall (grain smoothing), units d
  double wall_radius = 0.0;   // particles are pushed to stay within wall_radius - d/2
  double k_wall = 1.0;        // wall stiffness, units k
};

}  // namespace gp
