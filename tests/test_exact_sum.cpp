// The exact sum (core/forces/exact_sum.hpp) and the tallies built on it: the
// correctly rounded sum of the terms whatever their order and however they
// are split into partial sums, and force tallies, kinetic tensor and bond
// strain statistics that do not depend on the thread count or on the order
// the particles are stored in.
#include <catch2/catch.hpp>

#include <omp.h>

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include "core/backend/backend.hpp"
#include "core/build/fire.hpp"
#include "core/forces/exact_sum.hpp"
#include "core/measure/bond_strain.hpp"
#include "core/measure/thermo.hpp"
#include "core/state/parallel.hpp"
#include "scenes.hpp"

using namespace gp;
using namespace gp::test;

namespace {

std::uint64_t bits_of(double x) { return std::bit_cast<std::uint64_t>(x); }

// The six components of two tensors are the same bits.
void require_same_bits(const Sym6& a, const Sym6& b) {
  for (int c = 0; c < 6; ++c) REQUIRE(bits_of(a.v[c]) == bits_of(b.v[c]));
}

std::vector<std::int64_t> flat_of(const ExactSum& s) {
  std::vector<std::int64_t> f(ExactSum::flat_words);
  s.to_flat(f.data());
  return f;
}

// The parts' flat forms summed element-wise, as MPI_Allreduce with MPI_SUM
// sums them (an ExactSum's or a TallySums').
template <class Parts>
std::vector<std::int64_t> summed_flat(const std::vector<Parts>& parts) {
  std::vector<std::int64_t> sum(Parts::flat_words, 0), one(Parts::flat_words);
  for (const Parts& p : parts) {
    p.to_flat(one.data());
    for (std::size_t k = 0; k < one.size(); ++k) sum[k] += one[k];
  }
  return sum;
}

// n terms of 53 bits with exponents in [lo, lo + span) and random signs, and
// their binary128 sum, exact while every partial sum fits 113 bits (the
// callers keep span + 53 + log2(n) below that).
std::vector<double> window_terms(int n, int lo, int span, std::uint64_t seed, __float128& q) {
  std::mt19937_64 g(seed);
  std::vector<double> t;
  q = 0;
  for (int i = 0; i < n; ++i) {
    double x = std::ldexp(1.0 + uniform(g), lo + int(g() % std::uint64_t(span)));
    if (g() & 1) x = -x;
    t.push_back(x);
    q += x;
  }
  return t;
}

double exact_sum(const std::vector<double>& terms) {
  ExactSum s;
  for (double x : terms) s.add(x);
  return s.value();
}

// Terms of both signs spread over the whole exponent range, subnormals and
// signed zeros included: cancellation at every scale.
std::vector<double> wild_terms(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 g(seed);
  std::vector<double> t;
  for (std::size_t i = 0; i < n; ++i) {
    const double m = 1.0 + uniform(g);
    const int e = int(g() % 2080) - 1075;  // 2^-1075 (underflows to 0 or the least subnormal) to 2^1004
    double x = std::ldexp(m, e);
    if (g() & 1) x = -x;
    t.push_back(x);
    if (i % 7 == 0) t.push_back(-x);  // exact cancellation
    if (i % 101 == 0) t.push_back((g() & 1) ? 0.0 : -0.0);
  }
  return t;
}

// The sum of the terms split into `parts` partial sums (of shuffled terms),
// merged in a shuffled order.
double split_sum(std::vector<double> terms, int parts, std::uint64_t seed) {
  std::mt19937_64 g(seed);
  std::shuffle(terms.begin(), terms.end(), g);
  std::vector<ExactSum> partial(static_cast<std::size_t>(parts));
  for (double x : terms) partial[g() % std::size_t(parts)].add(x);
  std::shuffle(partial.begin(), partial.end(), g);
  ExactSum total;
  for (const ExactSum& p : partial) total.merge(p);
  return total.value();
}

// The same through the flat form: each part's flat array, summed element-wise
// as MPI_Allreduce with MPI_SUM does, read back.
double flat_sum(const std::vector<double>& terms, int parts) {
  std::vector<ExactSum> partial(static_cast<std::size_t>(parts));
  for (std::size_t i = 0; i < terms.size(); ++i) partial[i % std::size_t(parts)].add(terms[i]);
  return ExactSum::from_flat(summed_flat(partial).data()).value();
}

}  // namespace

TEST_CASE("An exact sum has the same bits for any order of the terms and any split into merged parts",
          "[forces][exact]") {
  const std::vector<double> terms = wild_terms(20000, 5);
  const double ref = exact_sum(terms);
  REQUIRE(std::isfinite(ref));
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    for (int parts : {1, 2, 3, 8, 61}) {
      INFO("seed " << seed << " parts " << parts);
      REQUIRE(bits_of(split_sum(terms, parts, seed)) == bits_of(ref));
    }
  }
  for (int parts : {1, 2, 5, 1024}) REQUIRE(bits_of(flat_sum(terms, parts)) == bits_of(ref));
  // and the reverse order, which a compensated sum would round differently
  std::vector<double> rev(terms.rbegin(), terms.rend());
  REQUIRE(bits_of(exact_sum(rev)) == bits_of(ref));
}

TEST_CASE("An exact sum is the correctly rounded sum of the terms", "[forces][exact]") {
  SECTION("cancellation keeps the small terms") {
    CHECK(exact_sum({1e300, 1.0, -1e300}) == 1.0);
    CHECK(exact_sum({1e300, 1.0, -1e300, 1e-300}) == 1.0 + 0.0);  // 1 + 1e-300 rounds to 1
    CHECK(exact_sum({DBL_MAX, 1e-300, -DBL_MAX}) == 1e-300);
    CHECK(exact_sum({0x1p1000, 0x1p-1000, -0x1p1000, 0x1p-1000}) == 0x1p-999);
  }
  SECTION("round to nearest even, with the bits below the last kept one") {
    CHECK(exact_sum({1.0, 0x1p-53}) == 1.0);                            // a tie: to even
    CHECK(exact_sum({1.0, 0x1p-53, 0x1p-200}) == 1.0 + 0x1p-52);        // above the tie
    CHECK(exact_sum({1.0 + 0x1p-52, 0x1p-53}) == 1.0 + 0x1p-51);        // a tie to the even above
    CHECK(exact_sum({1.0, 0x1p-53, -0x1p-1074}) == 1.0);                // below the tie
    CHECK(exact_sum({-1.0, -0x1p-53, -0x1p-200}) == -(1.0 + 0x1p-52));  // negative totals alike
    CHECK(exact_sum({0x1p53 - 1.0, 0.5}) == 0x1p53);                    // the carry of the rounding
  }
  SECTION("subnormals and the least subnormal") {
    const double tiny = std::numeric_limits<double>::denorm_min();
    CHECK(exact_sum({tiny, tiny, tiny}) == 3 * tiny);
    CHECK(exact_sum({DBL_MIN, -tiny}) == std::nextafter(DBL_MIN, 0.0));
    CHECK(exact_sum({0x1p-1022, 0x1p-1022, -0x1p-1023}) == 0x1.8p-1022);
    std::vector<double> many(3000, tiny);  // past the carry interval
    CHECK(exact_sum(many) == 3000 * tiny);
  }
  SECTION("totals beyond the double round to infinity, exact totals within it stay finite") {
    CHECK(exact_sum({DBL_MAX, DBL_MAX}) == std::numeric_limits<double>::infinity());
    CHECK(exact_sum({-DBL_MAX, -DBL_MAX}) == -std::numeric_limits<double>::infinity());
    // the largest double and half an ulp above it rounds to infinity (a tie, to even)
    CHECK(exact_sum({DBL_MAX, 0x1p970}) == std::numeric_limits<double>::infinity());
    CHECK(exact_sum({DBL_MAX, 0x1p969}) == DBL_MAX);
    std::vector<double> up(5000, DBL_MAX), down(4999, -DBL_MAX);  // 2^1036 on the way, many carry passes
    up.insert(up.end(), down.begin(), down.end());
    CHECK(exact_sum(up) == DBL_MAX);
  }
  SECTION("against a binary128 reference where that is exact") {
    // 4000 terms of 53 bits between 2^-30 and 2^30: every partial sum needs
    // at most 60 + 53 + 12 bits, within binary128's 113, so its sum is exact
    // and its conversion to double the single correct rounding
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      __float128 q;
      const std::vector<double> t = window_terms(4000, -30, 48, seed, q);
      INFO("seed " << seed);
      REQUIRE(bits_of(exact_sum(t)) == bits_of(double(q)));
    }
  }
}

TEST_CASE("An exact sum propagates NaN and infinities and signs zero as the plain sum does", "[forces][exact]") {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(std::isnan(exact_sum({1.0, nan, 2.0})));
  CHECK(std::isnan(exact_sum({inf, -inf})));
  CHECK(std::isnan(exact_sum({inf, 1.0, nan})));
  CHECK(exact_sum({1.0, inf, -1e308}) == inf);
  CHECK(exact_sum({-inf, 1e308}) == -inf);
  // NaN from a part survives the merge and the flat form
  ExactSum a, b;
  a.add(1.0);
  b.add(nan);
  a.merge(b);
  CHECK(std::isnan(a.value()));
  std::vector<std::int64_t> f(ExactSum::flat_words);
  a.to_flat(f.data());
  CHECK(std::isnan(ExactSum::from_flat(f.data()).value()));
  // zeros: -0 only when every term is -0, as x_1 + ... + x_n in any order
  CHECK(!std::signbit(ExactSum{}.value()));
  CHECK(std::signbit(exact_sum({-0.0})));
  CHECK(std::signbit(exact_sum({-0.0, -0.0})));
  CHECK(!std::signbit(exact_sum({-0.0, 0.0})));
  CHECK(!std::signbit(exact_sum({1.0, -1.0})));
  CHECK(!std::signbit(exact_sum({-0.0, -1.0, 1.0})));
  ExactSum z1, z2;
  z1.add(-0.0);
  z2.add(-0.0);
  z1.merge(z2);
  CHECK(std::signbit(z1.value()));
  z1.merge(ExactSum{});  // an empty part adds no term
  CHECK(std::signbit(z1.value()));
}

namespace {

// A compacted bonded gas with contacts and yielded bonds, above
// parallel_min_particles: what a thermo row tallies. Its contact list is
// rebuilt at the end, which wraps the positions into the box as a rebuild
// after a renumbering does (a wrapped x differs from x in its last bits,
// and so would the terms).
System tallied_scene() {
  System s = bonded_gas(6000, 17.5, 71);
  Integrator integ = compaction(s, 2e-3);
  integ.run(s, 150);
  s.contacts.invalidate();
  refresh_contacts(s);
  return s;
}

void require_same_bits(const ForceTally& a, const ForceTally& b) {
  require_same_bits(a.virial, b.virial);
  REQUIRE(bits_of(a.e_bond) == bits_of(b.e_bond));
  REQUIRE(bits_of(a.e_contact) == bits_of(b.e_contact));
  REQUIRE(bits_of(a.e_wall) == bits_of(b.e_wall));
  REQUIRE(a.contact_entries == b.contact_entries);
  REQUIRE(a.yield_entries == b.yield_entries);
}

// The same particles stored in a shuffled order (bond rows and contact list
// renumbered with them).
System permuted(const System& s, std::uint64_t seed) {
  System p = s;
  std::vector<std::size_t> order(s.size());
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 g(seed);
  std::shuffle(order.begin(), order.end(), g);
  p.particles.permute(order);
  p.bonds.permute(order);
  p.contacts.invalidate();
  refresh_contacts(p);
  return p;
}

}  // namespace

TEST_CASE("The force tally kinetic tensor and bond strain sums have the same bits for 1 and 2 threads",
          "[forces][exact][threads]") {
  const System base = tallied_scene();
  REQUIRE(base.size() >= parallel_min_particles);
  const int saved = omp_get_max_threads();
  std::vector<ForceTally> tallies;
  std::vector<Sym6> kinetic;
  std::vector<BondStrainStats> strains;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    System s = base;
    tallies.push_back(compute_forces(s, true));
    kinetic.push_back(kinetic_tensor(s));
    strains.push_back(bond_strain_stats(s, {}));
  }
  omp_set_num_threads(saved);
  REQUIRE(tallies[0].contact_entries > 0);
  REQUIRE(tallies[0].yield_entries > 0);
  require_same_bits(tallies[0], tallies[1]);
  require_same_bits(kinetic[0], kinetic[1]);
  REQUIRE(bits_of(strains[0].mean) == bits_of(strains[1].mean));
  REQUIRE(bits_of(strains[0].rms) == bits_of(strains[1].rms));
}

TEST_CASE("The force tally kinetic tensor and bond strain sums have the same bits in any memory order",
          "[forces][exact]") {
  const System base = tallied_scene();
  System a = base;
  const ForceTally ta = compute_forces(a, true);
  REQUIRE(ta.contact_entries > 0);
  const Sym6 ka = kinetic_tensor(a);
  const BondStrainStats sa = bond_strain_stats(a, {});
  for (std::uint64_t seed : {3, 4}) {
    INFO("permutation seed " << seed);
    System b = permuted(base, seed);
    REQUIRE(b.particles.id != base.particles.id);  // really another order
    const ForceTally tb = compute_forces(b, true);
    require_same_bits(ta, tb);
    const Sym6 kb = kinetic_tensor(b);
    require_same_bits(ka, kb);
    const BondStrainStats sb = bond_strain_stats(b, {});
    REQUIRE(bits_of(sa.mean) == bits_of(sb.mean));
    REQUIRE(bits_of(sa.mean_abs) == bits_of(sb.mean_abs));
    REQUIRE(bits_of(sa.rms) == bits_of(sb.rms));
  }
  // the jobs' own renumbering too
  System c = base;
  c.sort_spatially();
  refresh_contacts(c);
  require_same_bits(ta, compute_forces(c, true));
}

TEST_CASE("A tally's flat form summed element-wise over parts gives the merged tally", "[forces][exact]") {
  // as the MPI layer reduces it: MPI_Allreduce of TallySums::to_flat with
  // MPI_INT64_T and MPI_SUM, max_bond_strain apart with MPI_MAX
  std::mt19937_64 g(9);
  std::vector<TallySums> parts(3);
  for (TallySums& p : parts) {
    for (int k = 0; k < 500; ++k) {
      const Vec3 d{uniform(g) - 0.5, uniform(g) - 0.5, uniform(g) - 0.5};
      p.e_bond += uniform(g);
      p.e_contact += 1e-9 * uniform(g);
      p.virial.add_outer(d, d, uniform(g) - 0.5);
    }
    p.contact_entries = g() % 100;
    p.yield_entries = g() % 100;
  }
  TallySums merged;
  for (const TallySums& p : parts) merged.merge(p);
  require_same_bits(merged.value(), TallySums::from_flat(summed_flat(parts).data()).value());
}

// The terms are held in a buffer of ExactSum::batch and added a buffer at a
// time: in one pass when their digits lie close together, term by term
// otherwise. Both must give the same limbs, and merge, value and to_flat
// must see the terms still in a partial buffer.
TEST_CASE("An exact sum's buffered terms count at merge value and to_flat for every fill of the buffer",
          "[forces][exact]") {
  const int b = ExactSum::batch;
  for (int n : {0, 1, 2, b - 1, b, b + 1, 2 * b - 1, 3 * b + 7, ExactSum::carry_interval - 1, ExactSum::carry_interval,
                ExactSum::carry_interval + 1, 5 * ExactSum::carry_interval + b / 2}) {
    __float128 q;
    const std::vector<double> t = window_terms(n, -20, 40, std::uint64_t(n) + 3, q);
    const double ref = double(q);  // exact: 40 + 53 + 13 bits
    INFO("n " << n);
    ExactSum s;
    for (double x : t) s.add(x);
    REQUIRE(bits_of(s.value()) == bits_of(ref));
    REQUIRE(bits_of(s.value()) == bits_of(ref));  // value leaves the sum as it was
    REQUIRE(bits_of(ExactSum::from_flat(flat_of(s).data()).value()) == bits_of(ref));
    ExactSum m;  // merged into an empty sum, and an empty sum merged in
    m.merge(s);
    m.merge(ExactSum{});
    REQUIRE(bits_of(m.value()) == bits_of(ref));
    REQUIRE(flat_of(m) == flat_of(s));
    // the terms split at every point into two sums, each with a partial buffer
    for (int cut : {0, 1, n / 3, n / 2, n - 1}) {
      if (cut < 0 || cut > n) continue;
      ExactSum a, c;
      for (int i = 0; i < n; ++i) (i < cut ? a : c).add(t[std::size_t(i)]);
      a.merge(c);
      REQUIRE(flat_of(a) == flat_of(s));
    }
    // more terms after a value, to_flat or merge: none lost, none twice
    ExactSum r;
    for (int i = 0; i < n; ++i) {
      r.add(t[std::size_t(i)]);
      if (i % 37 == 5) (void)r.value();
      if (i % 53 == 7) (void)flat_of(r);
      if (i % 71 == 9) r.merge(ExactSum{});
    }
    REQUIRE(flat_of(r) == flat_of(s));
  }
}

TEST_CASE("An exact sum's batch pass and term by term pass give the same limbs", "[forces][exact]") {
  // Terms within a few digits go through the batch pass; the same terms with
  // exactly cancelling pairs far above and below them interleaved force every
  // buffer term by term. The exact sums are equal, so are the flat forms.
  // Exponents from -62 over 100 binades fill the batch pass's whole window
  // of digits; from 994 they reach the top digit.
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    for (const auto& [lo, span] : {std::pair{-3, 6}, std::pair{-40, 70}, std::pair{-1074, 30}, std::pair{960, 30},
                                   std::pair{-30, 48}, std::pair{-62, 100}, std::pair{994, 29}}) {
      __float128 q;
      const std::vector<double> t = window_terms(3000, lo, span, seed, q);
      ExactSum narrow, mixed;
      for (std::size_t i = 0; i < t.size(); ++i) {
        narrow.add(t[i]);
        mixed.add(t[i]);
        if (i % 97 == 0) {
          const double far = (i % 2 ? 0x1p600 : 0x1p-900) * (1.0 + 0x1p-40 * double(i));
          mixed.add(far);
          mixed.add(-far);
        }
      }
      INFO("seed " << seed << " lo " << lo << " span " << span);
      REQUIRE(flat_of(narrow) == flat_of(mixed));
      REQUIRE(bits_of(narrow.value()) == bits_of(mixed.value()));
      if (lo > -1000 && lo < 900 && span <= 48) REQUIRE(bits_of(narrow.value()) == bits_of(double(q)));
    }
  }
  SECTION("a batch of terms with the largest parts each limb can take") {
    // (2^53 - 1) 2^45 has its lowest bit at bit 31 of a digit: its upper limb
    // part is just below 2^52, the most any term adds to a limb; 10^5 of them
    // run through about 100 carry passes and every batch pass
    const double x = (0x1p53 - 1.0) * 0x1p45;
    ExactSum s;
    for (int i = 0; i < 100000; ++i) s.add(i % 3 ? x : -x);
    __int128 net = 0;  // the count of +x less that of -x
    for (int i = 0; i < 100000; ++i) net += i % 3 ? 1 : -1;
    const double ref = std::ldexp(double(net * ((__int128(1) << 53) - 1)), 45);  // int128 to double rounds once
    REQUIRE(bits_of(s.value()) == bits_of(ref));
  }
}

TEST_CASE("An exact sum sees NaN infinities and signed zeros held in a partial buffer", "[forces][exact]") {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const int b = ExactSum::batch;
  for (int before : {0, 1, b - 1, b, b + 3}) {
    INFO("terms before " << before);
    const auto with = [&](std::initializer_list<double> last) {
      ExactSum s;
      for (int i = 0; i < before; ++i) s.add(1.0 + i);
      for (double x : last) s.add(x);
      return s;
    };
    const double base = before * (before + 1) / 2.0;  // 1 + ... + before, exact
    CHECK(std::isnan(with({nan}).value()));
    CHECK(std::isnan(with({inf, -inf}).value()));
    CHECK(with({inf}).value() == inf);
    CHECK(with({-inf, 2.0}).value() == -inf);
    CHECK(bits_of(with({-0.0}).value()) == bits_of(before ? base : -0.0));
    CHECK(bits_of(with({-0.0, 0.0}).value()) == bits_of(base));
    // through merge and the flat form, the flags of a partial buffer
    ExactSum m;
    m.merge(with({nan}));
    CHECK(std::isnan(m.value()));
    CHECK(std::isnan(ExactSum::from_flat(flat_of(with({nan})).data()).value()));
    CHECK(ExactSum::from_flat(flat_of(with({-inf})).data()).value() == -inf);
  }
  SECTION("-0 terms in a full buffer of the batch pass") {
    ExactSum zeros, mixed;
    for (int i = 0; i < 3 * b + 5; ++i) zeros.add(-0.0);  // only -0: -0, across full buffers
    CHECK(bits_of(zeros.value()) == bits_of(-0.0));
    CHECK(bits_of(ExactSum::from_flat(flat_of(zeros).data()).value()) == bits_of(-0.0));
    for (int i = 0; i < 3 * b + 5; ++i) mixed.add(i % 2 ? -0.0 : 0x1p-3 * i);
    double ref = 0;
    for (int i = 0; i < 3 * b + 5; i += 2) ref += 0x1p-3 * i;  // small integers over 8: exact
    CHECK(bits_of(mixed.value()) == bits_of(ref));
    ExactSum plus;  // +0 and -0 in one buffer: +0
    for (int i = 0; i < b; ++i) plus.add(i == b / 2 ? 0.0 : -0.0);
    CHECK(bits_of(plus.value()) == bits_of(0.0));
    ExactSum late;  // a NaN as the last term of a full buffer
    for (int i = 0; i < b - 1; ++i) late.add(1.0);
    late.add(nan);
    late.add(1.0);
    CHECK(std::isnan(late.value()));
  }
}

TEST_CASE("An exact tensor sum's held terms count at merge value and to_flat as six exact sums do", "[forces][exact]") {
  // ExactSym6::add_outer holds its six terms under one count of its own:
  // the same terms added one by one into six exact sums are the reference
  const int b = ExactSum::batch;
  std::mt19937_64 g(17);
  for (int n : {0, 1, b - 1, b, b + 1, 3 * b + 5, ExactSum::carry_interval + 3}) {
    INFO("n " << n);
    ExactSym6 t, a, c;
    ExactSum ref[6];
    for (int i = 0; i < n; ++i) {
      const Vec3 x{uniform(g) - 0.5, std::ldexp(uniform(g) - 0.5, int(g() % 200) - 100), -uniform(g)};
      const Vec3 y{uniform(g), uniform(g) - 0.5, i % 5 ? 0.0 : -0.0};
      const double s = i % 7 ? uniform(g) : -1.0;
      t.add_outer(x, y, s);
      (i % 3 ? a : c).add_outer(x, y, s);
      ref[0].add(s * x.x * y.x);
      ref[1].add(s * x.y * y.y);
      ref[2].add(s * x.z * y.z);
      ref[3].add(s * x.x * y.y);
      ref[4].add(s * x.x * y.z);
      ref[5].add(s * x.y * y.z);
    }
    const Sym6 v = t.value();
    std::vector<std::int64_t> flat(ExactSym6::flat_words), part(ExactSym6::flat_words);
    t.to_flat(flat.data());
    for (int k = 0; k < 6; ++k) {
      REQUIRE(bits_of(v.v[k]) == bits_of(ref[k].value()));
      ref[k].to_flat(part.data());
      REQUIRE(std::equal(part.begin(), part.begin() + std::ptrdiff_t(ExactSum::flat_words),
                         flat.begin() + std::ptrdiff_t(k * ExactSum::flat_words)));
    }
    a.merge(c);  // two partial buffers merged
    std::vector<std::int64_t> merged(ExactSym6::flat_words);
    a.to_flat(merged.data());
    REQUIRE(merged == flat);
    require_same_bits(ExactSym6::from_flat(flat.data()).value(), v);
    t.add_outer({1.0, 2.0, 3.0}, {std::numeric_limits<double>::infinity(), 1.0, 1.0});  // held, then read
    REQUIRE(t.value().v[0] == std::numeric_limits<double>::infinity());
    ref[1].add(1.0 * 2.0 * 1.0);
    REQUIRE(bits_of(t.value().v[1]) == bits_of(ref[1].value()));
  }
}
