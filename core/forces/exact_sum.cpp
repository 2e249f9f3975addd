#include "core/forces/exact_sum.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

namespace gp {

// The term's 53 bits go into two limbs; NaN, infinities and -0 only set flags.
void ExactSum::add_one(std::uint64_t bits) {
  const std::uint32_t e = std::uint32_t(bits >> 52) & 0x7FF;
  if (e == 0x7FF || bits == sign_bit) [[unlikely]] {
    add_rare(bits);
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
  if (--room_ == 0) [[unlikely]]
    normalise();
}

// The held terms at once. When none is NaN or infinite and their lowest
// digits span at most `window - 2` digits, each term's two limb parts go
// into `window` local sums by digit (a loop without branches nor memory
// dependences between terms, which the compiler vectorises), added to the
// limbs at the end; otherwise term by term. Either way every bit of every
// term lands in the limbs: the integer the limbs hold is the same.
void ExactSum::flush() {
  const int n = held_;
  if (n == 0) return;
  held_ = 0;
  constexpr int window = 5;
  constexpr std::int64_t none = 1 << 20;  // above any digit
  // a partial buffer is padded with +0 (no bits, no flag): both loops then
  // run over the whole buffer, a count the compiler vectorises fully
  for (int i = n; i < batch; ++i) held_terms_[i] = 0.0;
  std::int64_t rare = 0, neg_zeros = 0, k_lo = none, k_hi = 0;
  for (int i = 0; i < batch; ++i) {
    const std::uint64_t bits = std::bit_cast<std::uint64_t>(held_terms_[i]);
    const std::int64_t e = std::int64_t(bits >> 52) & 0x7FF;
    rare |= std::int64_t(e == 0x7FF);
    neg_zeros += std::int64_t(bits == sign_bit);
    const std::int64_t k = (e - std::int64_t(e != 0)) >> 5;
    k_lo = std::min(k_lo, (bits << 1) != 0 ? k : none);  // zeros add nothing: any digit does
    k_hi = std::max(k_hi, k);
  }
  // the window's lowest digit, low enough for the window to end at the top limb
  const std::int64_t k0 = std::min({k_lo, k_hi, std::int64_t(limbs - window)});
  if (rare || k_hi - k0 > window - 2) {
    for (int i = 0; i < n; ++i) add_one(std::bit_cast<std::uint64_t>(held_terms_[i]));
    return;
  }
  // -0 terms only set their flag (as add_rare); the others count against
  // room_ (normalise's flag of terms other than -0) and each puts less than
  // 2^53 into any one limb, as add_one does; room_ stays above 0 for
  // add_one's count
  if (neg_zeros) neg_zero_ = 1;
  const std::int32_t counted = std::int32_t(n - neg_zeros);
  if (room_ <= counted) normalise();
  room_ -= counted;
  std::int64_t a0 = 0, a1 = 0, a2 = 0, a3 = 0, a4 = 0;
  for (int i = 0; i < batch; ++i) {
    const std::uint64_t bits = std::bit_cast<std::uint64_t>(held_terms_[i]);
    const std::uint64_t e = (bits >> 52) & 0x7FF;
    const std::uint64_t normal = e != 0;
    const std::uint64_t m = (bits & ((std::uint64_t(1) << 52) - 1)) | (normal << 52);
    const std::uint64_t pos = e - normal;
    const std::int64_t j = std::int64_t(pos >> 5) - k0;
    const std::uint64_t low = pos & 31;
    const std::int64_t neg = -std::int64_t(bits >> 63);
    std::int64_t lo = std::int64_t((m << low) & 0xFFFFFFFFu);
    std::int64_t hi = std::int64_t(m >> (32 - low));
    lo = (lo ^ neg) - neg;
    hi = (hi ^ neg) - neg;
    const std::int64_t s0 = -std::int64_t(j == 0), s1 = -std::int64_t(j == 1);  // all ones or 0
    const std::int64_t s2 = -std::int64_t(j == 2), s3 = -std::int64_t(j == 3);
    a0 += lo & s0;
    a1 += (lo & s1) + (hi & s0);
    a2 += (lo & s2) + (hi & s1);
    a3 += (lo & s3) + (hi & s2);
    a4 += hi & s3;
  }
  std::int64_t* l = limb_ + k0;
  l[0] += a0;
  l[1] += a1;
  l[2] += a2;
  l[3] += a3;
  l[4] += a4;
}

void ExactSum::merge(const ExactSum& o) {
  flush();
  normalise();
  ExactSum c = o;
  c.flush();
  c.normalise();
  for (int k = 0; k < limbs; ++k) limb_[k] += c.limb_[k];
  nan_ |= c.nan_;
  pos_inf_ |= c.pos_inf_;
  neg_inf_ |= c.neg_inf_;
  neg_zero_ |= c.neg_zero_;
  other_ |= c.other_;
  // both normalised: every limb but the top below 2^33 now, room for
  // carry_interval more terms before the next carry pass
}

void ExactSum::add_rare(std::uint64_t bits) {
  if (bits == sign_bit) {
    neg_zero_ = 1;
    return;
  }
  other_ = 1;
  if (bits & ((std::uint64_t(1) << 52) - 1)) nan_ = 1;
  else if (bits >> 63) neg_inf_ = 1;
  else pos_inf_ = 1;
}

void ExactSum::normalise() {
  if (room_ != carry_interval) other_ = 1;  // finite terms other than -0 were added
  for (int k = 0; k + 1 < limbs; ++k) {
    const std::int64_t c = limb_[k] >> digit_bits;  // floor division (arithmetic shift)
    limb_[k] -= c * (std::int64_t(1) << digit_bits);
    limb_[k + 1] += c;
  }
  room_ = carry_interval;
}

void ExactSym6::flush() {
  for (ExactSum& e : v_) {
    e.held_ = held_;
    e.flush();
  }
  held_ = 0;
}

void ExactSym6::merge(const ExactSym6& o) {
  flush();
  ExactSym6 c = o;
  c.flush();
  for (int k = 0; k < 6; ++k) v_[k].merge(c.v_[k]);
}

Sym6 ExactSym6::value() const {
  ExactSym6 c = *this;
  c.flush();
  Sym6 out;
  for (int k = 0; k < 6; ++k) out.v[k] = c.v_[k].value();
  return out;
}

void ExactSym6::to_flat(std::int64_t* out) const {
  ExactSym6 c = *this;
  c.flush();
  for (int k = 0; k < 6; ++k) c.v_[k].to_flat(out + k * ExactSum::flat_words);
}

ExactSym6 ExactSym6::from_flat(const std::int64_t* in) {
  ExactSym6 s;
  for (int k = 0; k < 6; ++k) s.v_[k] = ExactSum::from_flat(in + k * ExactSum::flat_words);
  return s;
}

double ExactSum::value() const {
  ExactSum c = *this;
  c.flush();
  if (c.nan_ || (c.pos_inf_ && c.neg_inf_)) return std::numeric_limits<double>::quiet_NaN();
  if (c.pos_inf_) return std::numeric_limits<double>::infinity();
  if (c.neg_inf_) return -std::numeric_limits<double>::infinity();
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
  if (t < 0) return c.neg_zero_ && !c.other_ ? -0.0 : 0.0;
  const int lead = std::countl_zero(std::uint32_t(d[t]));
  int P = digit_bits * t + 31 - lead;  // the highest set bit, worth 2^(P - 1074)
  if (P < 53) {                        // at most 53 bits from 2^-1074 up: exactly a double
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

void ExactSum::to_flat(std::int64_t* out) const {
  ExactSum c = *this;
  c.flush();
  c.normalise();
  for (int k = 0; k < limbs; ++k) out[k] = c.limb_[k];
  out[limbs] = c.nan_;
  out[limbs + 1] = c.pos_inf_;
  out[limbs + 2] = c.neg_inf_;
  out[limbs + 3] = c.neg_zero_;
  out[limbs + 4] = c.other_;
}

ExactSum ExactSum::from_flat(const std::int64_t* in) {
  ExactSum s;
  for (int k = 0; k < limbs; ++k) s.limb_[k] = in[k];
  s.nan_ = in[limbs] != 0;
  s.pos_inf_ = in[limbs + 1] != 0;
  s.neg_inf_ = in[limbs + 2] != 0;
  s.neg_zero_ = in[limbs + 3] != 0;
  s.other_ = in[limbs + 4] != 0;
  s.normalise();
  return s;
}

}  // namespace gp
