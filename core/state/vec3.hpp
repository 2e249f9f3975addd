#pragma once
// A 3-vector of doubles and the few operations the kernels need.
#include <cmath>

namespace gp {

struct Vec3 {
  double x = 0.0, y = 0.0, z = 0.0;

  constexpr Vec3& operator+=(const Vec3& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    return *this;
  }
  constexpr Vec3& operator-=(const Vec3& o) {
    x -= o.x;
    y -= o.y;
    z -= o.z;
    return *this;
  }
  constexpr Vec3& operator*=(double s) {
    x *= s;
    y *= s;
    z *= s;
    return *this;
  }
  constexpr double operator[](int a) const { return a == 0 ? x : (a == 1 ? y : z); }
  constexpr double& operator[](int a) { return a == 0 ? x : (a == 1 ? y : z); }
  friend constexpr bool operator==(const Vec3&, const Vec3&) = default;
};

constexpr Vec3 operator+(Vec3 a, const Vec3& b) { return a += b; }
constexpr Vec3 operator-(Vec3 a, const Vec3& b) { return a -= b; }
constexpr Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
constexpr Vec3 operator*(double s, Vec3 a) { return a *= s; }
constexpr Vec3 operator*(Vec3 a, double s) { return a *= s; }
constexpr double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
constexpr double norm2(const Vec3& a) { return dot(a, a); }
inline double norm(const Vec3& a) { return std::sqrt(norm2(a)); }
constexpr Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// Symmetric 3x3 tensor in Voigt order xx, yy, zz, xy, xz, yz (LAMMPS's order).
struct Sym6 {
  double v[6] = {0, 0, 0, 0, 0, 0};
  constexpr Sym6& operator+=(const Sym6& o) {
    for (int k = 0; k < 6; ++k) v[k] += o.v[k];
    return *this;
  }
  constexpr Sym6& operator*=(double s) {
    for (double& c : v) c *= s;
    return *this;
  }
  constexpr double trace() const { return v[0] + v[1] + v[2]; }
  // Adds the outer product a (x) b, symmetrised.
  constexpr void add_outer(const Vec3& a, const Vec3& b, double s = 1.0) {
    v[0] += s * a.x * b.x;
    v[1] += s * a.y * b.y;
    v[2] += s * a.z * b.z;
    v[3] += s * a.x * b.y;
    v[4] += s * a.x * b.z;
    v[5] += s * a.y * b.z;
  }
};

}  // namespace gp
