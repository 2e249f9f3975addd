#pragma once
// An exact sum of doubles (a superaccumulator): a fixed-point number wide
// enough for the whole range of the double, so every term is added without
// rounding and the total is the exact sum rounded once, to nearest even. The
// result does not depend on the order of the terms nor on how they were
// split into partial sums merged in any order: a tally is then the same for
// any thread count, memory order of the particles or split over processes.
//
// Layout: 67 digits of 32 bits, digit k worth 2^(32 k - 1074) (the lowest
// is the least subnormal), each held in a signed 64-bit limb. A term's 53
// bits touch two limbs; a limb grows by less than 2^53 per term, so carries
// are propagated only every `carry_interval` terms. The top limb is signed
// and holds the sign of the total. The range, |sum| < 2^1101, covers more
// than 2^64 terms of DBL_MAX, so no count of terms a program can add
// overflows the limbs; a total beyond DBL_MAX rounds to +-inf as IEEE does.
//
// Non-finite terms propagate as in the plain sum: any NaN, or both +inf and
// -inf, give NaN; +inf alone +inf, -inf alone -inf. A zero total is -0 only
// when every term (at least one) was -0, as x_1 + ... + x_n gives in any
// order; the empty sum is +0.
//
// Across processes: to_flat writes `flat_words` int64 whose element-wise
// sum over up to 2^30 contributors (MPI_Allreduce with MPI_INT64_T and
// MPI_SUM) is exact, and from_flat reads such a sum back.
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "core/state/vec3.hpp"

namespace gp {

class ExactSum {
 public:
  static constexpr int limbs = 67;
  static constexpr int digit_bits = 32;
  static constexpr int carry_interval = 1024;  // terms between carry passes: limbs stay below 2^63
  // to_flat's layout: the limbs (normalised), then the counts of NaN, +inf
  // and -inf terms, of terms and of terms other than -0
  static constexpr std::size_t flat_words = std::size_t(limbs) + 5;

  void add(double x) {
    const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
    const std::uint32_t e = std::uint32_t(bits >> 52) & 0x7FF;
    if (e == 0x7FF) [[unlikely]] {
      add_special(bits);
      return;
    }
    std::uint64_t m = bits & ((std::uint64_t(1) << 52) - 1);
    if (e) m |= std::uint64_t(1) << 52;
    // x = +-m 2^(pos - 1074): the term's lowest bit is bit `low` of digit k
    const std::uint32_t pos = e ? e - 1 : 0;
    const std::uint32_t k = pos >> 5, low = pos & 31;
    const std::int64_t neg = -std::int64_t(bits >> 63);  // 0 or -1
    std::int64_t lo = std::int64_t((m << low) & 0xFFFFFFFFu);
    std::int64_t hi = std::int64_t(m >> (32 - low));
    lo = (lo ^ neg) - neg;
    hi = (hi ^ neg) - neg;
    limb_[k] += lo;
    limb_[k + 1] += hi;
    terms_ = 1;
    not_neg_zero_ |= std::int64_t(bits != (std::uint64_t(1) << 63));
    if (++pending_ >= carry_interval) [[unlikely]] normalise();
  }
  ExactSum& operator+=(double x) {
    add(x);
    return *this;
  }

  // Adds the terms of o (exact: limb-wise integer addition).
  void merge(const ExactSum& o) {
    normalise();
    ExactSum c = o;
    c.normalise();
    for (int k = 0; k < limbs; ++k) limb_[k] += c.limb_[k];
    nan_ |= c.nan_; pos_inf_ |= c.pos_inf_; neg_inf_ |= c.neg_inf_;
    terms_ |= c.terms_; not_neg_zero_ |= c.not_neg_zero_;
    // both normalised: every limb but the top below 2^33 now, room for
    // carry_interval more terms before the next carry pass
  }

  // The exact sum rounded to nearest even.
  double value() const;

  void to_flat(std::int64_t* out) const;
  // A sum of to_flat arrays of at most 2^30 contributors.
  static ExactSum from_flat(const std::int64_t* in);

 private:
  void add_special(std::uint64_t bits) {
    terms_ = 1;
    not_neg_zero_ = 1;
    if (bits & ((std::uint64_t(1) << 52) - 1)) nan_ = 1;
    else if (bits >> 63) neg_inf_ = 1;
    else pos_inf_ = 1;
  }
  // Propagates carries: limbs 0..65 into [0, 2^32), the top limb signed.
  void normalise() {
    for (int k = 0; k + 1 < limbs; ++k) {
      const std::int64_t c = limb_[k] >> digit_bits;  // floor division (arithmetic shift)
      limb_[k] -= c * (std::int64_t(1) << digit_bits);
      limb_[k + 1] += c;
    }
    pending_ = 0;
  }

  std::int64_t limb_[limbs] = {};
  std::int32_t pending_ = 0;
  // 0 or 1 each (the flat form's counts are folded back to 0 or 1)
  std::int64_t nan_ = 0, pos_inf_ = 0, neg_inf_ = 0, terms_ = 0, not_neg_zero_ = 0;
};

// Six exact sums for a symmetric tensor, in Sym6's order (xx yy zz xy xz yz).
struct ExactSym6 {
  ExactSum v[6];
  static constexpr std::size_t flat_words = 6 * ExactSum::flat_words;

  // Adds the terms Sym6::add_outer adds, each as it computes it.
  void add_outer(const Vec3& a, const Vec3& b, double s = 1.0) {
    v[0].add(s * a.x * b.x); v[1].add(s * a.y * b.y); v[2].add(s * a.z * b.z);
    v[3].add(s * a.x * b.y); v[4].add(s * a.x * b.z); v[5].add(s * a.y * b.z);
  }
  void merge(const ExactSym6& o) {
    for (int k = 0; k < 6; ++k) v[k].merge(o.v[k]);
  }
  Sym6 value() const {
    Sym6 out;
    for (int k = 0; k < 6; ++k) out.v[k] = v[k].value();
    return out;
  }
  void to_flat(std::int64_t* out) const {
    for (int k = 0; k < 6; ++k) v[k].to_flat(out + k * ExactSum::flat_words);
  }
  static ExactSym6 from_flat(const std::int64_t* in) {
    ExactSym6 s;
    for (int k = 0; k < 6; ++k) s.v[k] = ExactSum::from_flat(in + k * ExactSum::flat_words);
    return s;
  }
};

inline double ExactSum::value() const {
  if (nan_ || (pos_inf_ && neg_inf_)) return std::numeric_limits<double>::quiet_NaN();
  if (pos_inf_) return std::numeric_limits<double>::infinity();
  if (neg_inf_) return -std::numeric_limits<double>::infinity();
  ExactSum c = *this;
  c.normalise();
  const bool negative = c.limb_[limbs - 1] < 0;
  if (negative) {
    for (std::int64_t& l : c.limb_) l = -l;
    c.normalise();
  }
  const std::int64_t* d = c.limb_;
  const double sign = negative ? -1.0 : 1.0;
  // the top digit may exceed 32 bits only beyond 2^1070
  if (d[limbs - 1] >= (std::int64_t(1) << digit_bits)) return sign * std::numeric_limits<double>::infinity();
  int t = limbs - 1;
  while (t >= 0 && d[t] == 0) --t;
  if (t < 0) return terms_ && !not_neg_zero_ ? -0.0 : 0.0;
  const int lead = std::countl_zero(std::uint32_t(d[t]));
  int P = digit_bits * t + 31 - lead;  // the highest set bit, worth 2^(P - 1074)
  if (P < 53) {  // at most 53 bits from 2^-1074 up: exactly a double
    const std::uint64_t m = (t >= 1 ? std::uint64_t(d[1]) << 32 : 0) | std::uint64_t(d[0]);
    return sign * std::ldexp(double(m), -1074);
  }
  // the 64 bits from bit P down, and whether any bit below them is set
  unsigned __int128 w = 0;
  for (int k = t; k > t - 4; --k) w = (w << 32) | (k >= 0 ? std::uint64_t(d[k]) : 0);
  w <<= lead;
  const std::uint64_t top = std::uint64_t(w >> 64);
  bool sticky = std::uint64_t(w) != 0;
  for (int k = t - 4; k >= 0 && !sticky; --k) sticky = d[k] != 0;
  std::uint64_t mant = top >> 11;
  const std::uint64_t rest = top & 0x7FF, half = 0x400;
  if (rest > half || (rest == half && (sticky || (mant & 1)))) ++mant;
  if (mant == (std::uint64_t(1) << 53)) {
    mant >>= 1;
    ++P;
  }
  // mant 2^(P - 52 - 1074): a normal double (P >= 53), or beyond DBL_MAX
  if (P - 1074 > 1023) return sign * std::numeric_limits<double>::infinity();
  return sign * std::ldexp(double(mant), P - 52 - 1074);
}

inline void ExactSum::to_flat(std::int64_t* out) const {
  ExactSum c = *this;
  c.normalise();
  for (int k = 0; k < limbs; ++k) out[k] = c.limb_[k];
  out[limbs] = nan_; out[limbs + 1] = pos_inf_; out[limbs + 2] = neg_inf_;
  out[limbs + 3] = terms_; out[limbs + 4] = not_neg_zero_;
}

inline ExactSum ExactSum::from_flat(const std::int64_t* in) {
  ExactSum s;
  for (int k = 0; k < limbs; ++k) s.limb_[k] = in[k];
  s.nan_ = in[limbs] != 0; s.pos_inf_ = in[limbs + 1] != 0; s.neg_inf_ = in[limbs + 2] != 0;
  s.terms_ = in[limbs + 3] != 0; s.not_neg_zero_ = in[limbs + 4] != 0;
  s.normalise();
  return s;
}

}  // namespace gp
