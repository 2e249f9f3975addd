#pragma once
// Viscous drag -c v on every particle (units of c: m/tau), used by scene
// builders to quench a packing until its kinetic energy is gone.
#include "core/state/vec3.hpp"

namespace gp {

struct ViscousDrag {
  double c;
  void apply(const Vec3& v, Vec3& f) const { f -= c * v; }
};

}  // namespace gp
