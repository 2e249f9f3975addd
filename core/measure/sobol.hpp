#pragma once
// The three-dimensional Sobol low-discrepancy sequence (quasi-random points
// in [0, 1)^3) for the Monte Carlo packing fraction.
//
// Direction numbers are Joe & Kuo's (new-joe-kuo-6.21201, dimensions 1-3):
// dimension 1 is van der Corput in base 2, dimension 2 uses the primitive
// polynomial x + 1 (s = 1, a = 0, m = {1}), dimension 3 x^2 + x + 1
// (s = 2, a = 1, m = {1, 3}). 32-bit precision: at most 2^32 points.
//
// Points are produced in Antonov-Saleev (Gray-code) order: the i-th point is
// Sobol point number g(i) = i ^ (i >> 1), so consecutive points differ by one
// direction number. The first 2^m points are the same set as in natural order.
// Randomise with a Cranley-Patterson rotation (add a uniform shift mod 1) to
// get unbiased, independent replicas.
#include <array>
#include <cstdint>

namespace gp {

class Sobol3 {
 public:
  static constexpr int bits = 32;
  using Point = std::array<std::uint32_t, 3>;  // coordinates times 2^32

  Sobol3();

  // Sobol point number n in natural order (direct, O(bits)).
  Point natural(std::uint64_t n) const;
  // The i-th point in Gray-code order, i.e. natural(i ^ (i >> 1)).
  Point gray(std::uint64_t i) const { return natural(i ^ (i >> 1)); }
  // Steps x from gray(i - 1) to gray(i), i >= 1.
  void step(Point& x, std::uint64_t i) const {
    const int c = __builtin_ctzll(i);
    x[0] ^= v_[0][c];
    x[1] ^= v_[1][c];
    x[2] ^= v_[2][c];
  }
  static double to_unit(std::uint32_t u) { return double(u) * 0x1p-32; }

 private:
  std::uint32_t v_[3][bits];  // direction numbers v_[dim][k] = m_k / 2^(k+1), scaled by 2^32
};

}  // namespace gp
