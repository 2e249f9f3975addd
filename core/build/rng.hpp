#pragma once
// The builders' random numbers: std::mt19937_64 (its sequence is fixed by the
// standard for a given seed) turned into doubles by our own code, because the
// standard library's distributions are implementation-defined. So a seed
// gives the same scene on every platform and compiler (the transcendental
// functions of the random rotation come from the platform's libm).
#include <cmath>
#include <cstdint>
#include <random>

#include "core/state/vec3.hpp"

namespace gp {

class BuildRng {
 public:
  explicit BuildRng(std::uint64_t seed) : engine_(seed) {}

  // Uniform in [0, 1): the 53 high bits of one 64-bit draw, times 2^-53.
  double uniform() { return double(engine_() >> 11) * 0x1.0p-53; }
  std::uint64_t bits() { return engine_(); }

  // Uniform random rotation as a unit quaternion (w, x, y, z), Shoemake's
  // method (Graphics Gems III, 1992): three uniforms, uniform on SO(3).
  void quaternion(double q[4]) {
    const double u1 = uniform(), u2 = uniform(), u3 = uniform();
    const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
    const double two_pi = 6.283185307179586;
    q[0] = b * std::cos(two_pi * u3);
    q[1] = a * std::sin(two_pi * u2);
    q[2] = a * std::cos(two_pi * u2);
    q[3] = b * std::sin(two_pi * u3);
  }

 private:
  std::mt19937_64 engine_;
};

// A 3x3 rotation matrix (rows) and its action on a vector.
struct Rotation {
  double m[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  static Rotation from_quaternion(const double q[4]) {
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    Rotation r;
    r.m[0][0] = 1 - 2 * (y * y + z * z);
    r.m[0][1] = 2 * (x * y - w * z);
    r.m[0][2] = 2 * (x * z + w * y);
    r.m[1][0] = 2 * (x * y + w * z);
    r.m[1][1] = 1 - 2 * (x * x + z * z);
    r.m[1][2] = 2 * (y * z - w * x);
    r.m[2][0] = 2 * (x * z - w * y);
    r.m[2][1] = 2 * (y * z + w * x);
    r.m[2][2] = 1 - 2 * (x * x + y * y);
    return r;
  }
  Vec3 operator()(const Vec3& v) const {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z, m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
  }
};

}  // namespace gp
