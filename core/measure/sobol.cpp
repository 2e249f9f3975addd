#include "core/measure/sobol.hpp"

#include <stdexcept>

namespace gp {

namespace {
// Joe & Kuo's recurrence for the direction numbers of one dimension with
// primitive polynomial of degree s, coefficients a and initial m_1..m_s.
void direction_numbers(std::uint32_t* v, unsigned s, unsigned a, const unsigned* m) {
  for (unsigned i = 0; i < s && i < unsigned(Sobol3::bits); ++i) v[i] = std::uint32_t(m[i]) << (31 - i);
  for (unsigned i = s; i < unsigned(Sobol3::bits); ++i) {
    v[i] = v[i - s] ^ (v[i - s] >> s);
    for (unsigned k = 1; k < s; ++k)
      if ((a >> (s - 1 - k)) & 1u) v[i] ^= v[i - k];
  }
}
}  // namespace

Sobol3::Sobol3() {
  for (int k = 0; k < bits; ++k) v_[0][k] = std::uint32_t(1) << (31 - k);  // van der Corput
  const unsigned m2[] = {1};
  direction_numbers(v_[1], 1, 0, m2);
  const unsigned m3[] = {1, 3};
  direction_numbers(v_[2], 2, 1, m3);
}

Sobol3::Point Sobol3::natural(std::uint64_t n) const {
  if (n >> bits) throw std::out_of_range("Sobol3: more than 2^32 points");
  Point x{0, 0, 0};
  for (int k = 0; n != 0; ++k, n >>= 1)
    if (n & 1u) {
      x[0] ^= v_[0][k];
      x[1] ^= v_[1][k];
      x[2] ^= v_[2][k];
    }
  return x;
}

}  // namespace gp
