#include "core/build/sphere_packing.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "core/build/amorphous_packing.hpp"
#include "core/build/rng.hpp"
#include "core/system/system.hpp"

namespace gp {

namespace {
// Changes the cube's edge to `side`, positions moved affinely.
void rescale(System& s, double side) {
  const double f = side / s.box.lx;
  for (std::size_t i = 0; i < s.size(); ++i) {
    // unwrap first so particles across a face stay with their neighbours
    const Vec3 u = s.box.unwrap(s.particles.x[i], s.particles.image[i]);
    s.particles.x[i] = s.box.lo + f * (u - s.box.lo);
    s.particles.image[i] = {0, 0, 0};
  }
  s.box = Box::cube(side);
  for (std::size_t i = 0; i < s.size(); ++i) s.box.wrap(s.particles.x[i], s.particles.image[i]);
  s.contacts.invalidate();
  s.forces_current = false;
}
}  // namespace

SpherePacking jammed_sphere_packing(const SpherePackingOptions& o) {
  if (o.n == 0) throw std::invalid_argument("sphere packing: need at least one sphere");
  if (!(o.p_target > 0)) throw std::invalid_argument("sphere packing: target pressure must be positive");
  const double vol_spheres = double(o.n) * M_PI / 6.0;
  auto side_of = [&](double phi) { return std::cbrt(vol_spheres / phi); };

  System s;
  s.box = Box::cube(side_of(o.phi_start));
  s.effects.contacts = true;
  BuildRng rng(o.seed);
  insert_random(s, o.n, rng);

  FireOptions fo = o.fire;
  fo.f_tol = o.f_tol > 0 ? o.f_tol : 1e-3 * o.p_target;
  SpherePacking out;
  double phi = o.phi_start;
  out.fire_steps += fire_minimise(s, fo).steps;
  double P = pressure_now(s);
  // Bracket [phi_lo, phi_hi] with P(phi_lo) < target < P(phi_hi).
  double phi_lo = -1, P_lo = 0, phi_hi = -1, P_hi = 0;
  int retained = 0;                     // Illinois: the end kept at the last update (-1 lower, +1 upper)
  constexpr double phi_j_guess = 0.63;  // below any random jamming point of monodisperse spheres
  while (std::abs(P / o.p_target - 1.0) > o.p_rel_tol) {
    if (out.iterations >= o.max_iterations)
      throw std::runtime_error("sphere packing: pressure " + std::to_string(P) + " after " +
                               std::to_string(out.iterations) + " volume changes (target " +
                               std::to_string(o.p_target) + ")");
    // regula falsi on g(phi) = P(phi) - target, Illinois variant
    if (P > o.p_target) {  // replace the upper end; the lower one is retained
      if (retained == -1) P_lo = 0.5 * (P_lo - o.p_target) + o.p_target;
      phi_hi = phi;
      P_hi = P;
      retained = phi_lo > 0 ? -1 : 0;
    } else {  // replace the lower end; the upper one is retained
      if (retained == +1) P_hi = 0.5 * (P_hi - o.p_target) + o.p_target;
      phi_lo = phi;
      P_lo = P;
      retained = phi_hi > 0 ? +1 : 0;
    }
    double next;
    if (phi_lo > 0 && phi_hi > 0) {
      next = phi_lo + (o.p_target - P_lo) * (phi_hi - phi_lo) / (P_hi - P_lo);
    } else if (phi_hi > 0) {
      // P ~ c (phi - phi_J) above jamming: extrapolate with a guessed phi_J
      const double c = P_hi / std::max(phi_hi - phi_j_guess, 1e-3);
      next = std::max(phi_hi - (P_hi - o.p_target) / c, 0.5 * phi_hi);
    } else {
      next = std::min(phi_lo * 1.02, 0.74);  // unjammed only: compress
    }
    phi = next;
    rescale(s, side_of(phi));
    out.fire_steps += fire_minimise(s, fo).steps;
    P = pressure_now(s);
    ++out.iterations;
  }
  out.side = s.box.lx;
  out.phi = phi;
  out.pressure = P;
  out.centres = s.particles.x;
  return out;
}

}  // namespace gp
