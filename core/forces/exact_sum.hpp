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
#include <cstddef>
#include <cstdint>

#include "core/state/vec3.hpp"

namespace gp {

class ExactSum {
 public:
  static constexpr int limbs = 67;
  static constexpr int digit_bits = 32;
  static constexpr int carry_interval = 1024;  // terms between carry passes: limbs stay below 2^63
  static constexpr std::uint64_t sign_bit = std::uint64_t(1) << 63;
  // to_flat's layout: the limbs (normalised), then flags (0 or 1; summed
  // over contributors, counts) of NaN, +inf, -inf and -0 terms and of terms
  // other than -0
  static constexpr std::size_t flat_words = std::size_t(limbs) + 5;

  // Adds x exactly. The term is held in a buffer of `batch` terms, added
  // in one pass when it is full (flush, out of line in exact_sum.cpp: the
  // force kernels' translation units stay small enough for the compiler to
  // inline what their vector loops call) and before merge, value and
  // to_flat read the sum.
  static constexpr int batch = 64;
  void add(double x) {
    held_terms_[held_] = x;
    if (++held_ == batch) [[unlikely]]
      flush();
  }
  ExactSum& operator+=(double x) {
    add(x);
    return *this;
  }

  // Adds the terms of o (exact: limb-wise integer addition).
  void merge(const ExactSum& o);

  // The exact sum rounded to nearest even.
  double value() const;

  void to_flat(std::int64_t* out) const;
  // A sum of to_flat arrays of at most 2^30 contributors.
  static ExactSum from_flat(const std::int64_t* in);

 private:
  friend class ExactSym6;             // fills the buffers under its own count
  void flush();                       // adds the held terms
  void add_one(std::uint64_t bits);   // one term into its two limbs
  void add_rare(std::uint64_t bits);  // -0, NaN and infinities: flags only
  void normalise();                   // propagates carries: limbs 0..65 into [0, 2^32), the top limb signed

  std::int64_t limb_[limbs] = {};
  std::int32_t room_ = carry_interval;  // terms before the next carry pass
  // 0 or 1 each (the flat form's counts are folded back to 0 or 1): NaN,
  // +inf, -inf, -0 terms, and terms other than -0 (finite ones counted in
  // normalise)
  std::int32_t nan_ = 0, pos_inf_ = 0, neg_inf_ = 0, neg_zero_ = 0, other_ = 0;
  std::int32_t held_ = 0;  // terms in held_terms_, not yet in the limbs
  double held_terms_[batch] = {};
};

// Six exact sums for a symmetric tensor, in Sym6's order (xx yy zz xy xz yz).
// add_outer writes its six terms into the six sums' buffers under one count
// of its own (theirs stay 0 until flush), a store each and one count per
// call.
class ExactSym6 {
 public:
  static constexpr std::size_t flat_words = 6 * ExactSum::flat_words;

  // Adds the terms Sym6::add_outer adds, each as it computes it.
  void add_outer(const Vec3& a, const Vec3& b, double s = 1.0) {
    const std::int32_t n = held_;
    v_[0].held_terms_[n] = s * a.x * b.x;
    v_[1].held_terms_[n] = s * a.y * b.y;
    v_[2].held_terms_[n] = s * a.z * b.z;
    v_[3].held_terms_[n] = s * a.x * b.y;
    v_[4].held_terms_[n] = s * a.x * b.z;
    v_[5].held_terms_[n] = s * a.y * b.z;
    if (++held_ == ExactSum::batch) [[unlikely]]
      flush();
  }
  void merge(const ExactSym6& o);
  Sym6 value() const;
  void to_flat(std::int64_t* out) const;
  static ExactSym6 from_flat(const std::int64_t* in);

 private:
  void flush();  // the held terms into the six sums

  ExactSum v_[6];
  std::int32_t held_ = 0;  // terms held in each of v_'s buffers
};

}  // namespace gp
