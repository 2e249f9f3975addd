#include "core/measure/packing_fraction.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/measure/sobol.hpp"
#include "core/measure/solid_index.hpp"
#include "core/system/system.hpp"

namespace gp {

namespace {

// SplitMix64's output function: a bijective 64-bit mixer (Steele, Lea &
// Flood 2014). Used as a counter-based generator: value n of stream `key`
// is mix(key + n * golden), so point i needs no state from point i - 1.
inline std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
constexpr std::uint64_t golden = 0x9e3779b97f4a7c15ULL;
// Uniform in [0, 1) with 53 random bits.
inline double unit(std::uint64_t u) { return double(u >> 11) * 0x1p-53; }

// Streams of one seed: points for the random sampler, shifts for sobol.
inline std::uint64_t stream_key(std::uint64_t seed, std::uint64_t stream) {
  return mix(mix(seed ^ 0x5eed5eed5eed5eedULL) + stream * golden);
}

// Points are processed in fixed blocks, so the layout never depends on threads.
constexpr std::size_t block = 4096;

// Points [first, last) of the stream; a point's verdict depends on its index
// alone, so the counts of disjoint ranges add up to the count of their union.
std::uint64_t count_random(const SolidIndex& idx, std::uint64_t key, std::size_t first, std::size_t last) {
  const std::size_t nblocks = (last - first + block - 1) / block;
  std::uint64_t hits = 0;
#pragma omp parallel for schedule(static) reduction(+ : hits)
  for (std::size_t bl = 0; bl < nblocks; ++bl) {
    const std::size_t i0 = first + bl * block, i1 = std::min(last, i0 + block);
    for (std::size_t i = i0; i < i1; ++i) {
      const std::uint64_t c = key + 3 * std::uint64_t(i) * golden;
      const Vec3 f{unit(mix(c + golden)), unit(mix(c + 2 * golden)), unit(mix(c + 3 * golden))};
      hits += idx.solid_fractional(f);
    }
  }
  return hits;
}

// Sobol points [first, last) (Gray-code order), rotated by `shift` modulo 1.
std::uint64_t count_sobol(const SolidIndex& idx, const Sobol3& sob, const Vec3& shift, std::size_t first,
                          std::size_t last) {
  const std::size_t nblocks = (last - first + block - 1) / block;
  std::uint64_t hits = 0;
#pragma omp parallel for schedule(static) reduction(+ : hits)
  for (std::size_t bl = 0; bl < nblocks; ++bl) {
    const std::size_t i0 = first + bl * block, i1 = std::min(last, i0 + block);
    Sobol3::Point x = sob.gray(i0);
    for (std::size_t i = i0; i < i1; ++i) {
      if (i > i0) sob.step(x, i);
      Vec3 f;
      for (int k = 0; k < 3; ++k) {
        const double u = Sobol3::to_unit(x[k]) + shift[k];
        f[k] = u >= 1.0 ? u - 1.0 : u;
      }
      hits += idx.solid_fractional(f);
    }
  }
  return hits;
}

}  // namespace

namespace {

void check_options(const PhiOptions& opt) {
  if (opt.points == 0) throw std::invalid_argument("packing fraction: points must be positive");
  // counted exactly as a double, and no overflow in the blocks' bounds
  if (opt.points > (std::size_t(1) << 53))
    throw std::invalid_argument("packing fraction: more than 2^53 points (" + std::to_string(opt.points) + ")");
  const bool sobol = opt.sampler == PhiOptions::Sampler::sobol;
  if (sobol && opt.replicas < 2) throw std::invalid_argument("packing fraction: sobol needs replicas >= 2");
  if (sobol && opt.points < opt.replicas)
    throw std::invalid_argument("packing fraction: fewer points than sobol replicas");
  if (sobol && opt.points / opt.replicas > (std::size_t(1) << 32))
    throw std::invalid_argument("packing fraction: more than 2^32 sobol points per replica");
}

// Where share k of `shares` begins among n points: n / shares each, the
// first n % shares one more.
std::size_t share_begin(std::size_t n, int k, int shares) {
  const std::size_t K = std::size_t(shares), q = n / K, r = n % K;
  return std::size_t(k) * q + std::min(std::size_t(k), r);
}

}  // namespace

PhiCounts count_phi(const System& s, const PhiOptions& opt, int share, int shares) {
  check_options(opt);
  if (shares < 1 || share < 0 || share >= shares)
    throw std::invalid_argument("packing fraction: share " + std::to_string(share) + " of " + std::to_string(shares));
  const SolidIndex idx(s, opt.bin_width);
  PhiCounts c;
  c.hulls = idx.hulls();
  c.flat_grains = idx.flat_grains();
  if (opt.sampler != PhiOptions::Sampler::sobol) {
    c.hits = {count_random(idx, stream_key(opt.seed, 0), share_begin(opt.points, share, shares),
                           share_begin(opt.points, share + 1, shares))};
    return c;
  }
  const Sobol3 sob;
  const std::size_t R = opt.replicas, m = opt.points / R;
  const std::uint64_t key = stream_key(opt.seed, 1);
  c.hits.resize(R);
  for (std::size_t r = 0; r < R; ++r) {
    const std::uint64_t k = key + 3 * std::uint64_t(r) * golden;
    const Vec3 shift{unit(mix(k + golden)), unit(mix(k + 2 * golden)), unit(mix(k + 3 * golden))};
    c.hits[r] = count_sobol(idx, sob, shift, share_begin(m, share, shares), share_begin(m, share + 1, shares));
  }
  return c;
}

PhiResult phi_from_counts(const PhiCounts& c, const PhiOptions& opt) {
  PhiResult res;
  res.hulls = c.hulls;
  res.flat_grains = c.flat_grains;
  if (opt.sampler != PhiOptions::Sampler::sobol) {
    if (c.hits.size() != 1) throw std::invalid_argument("packing fraction: random counts have one entry");
    const double n = double(opt.points);
    res.points = opt.points;
    res.phi = double(c.hits[0]) / n;
    res.phi_err = std::sqrt(res.phi * (1.0 - res.phi) / n);
    return res;
  }
  const std::size_t R = opt.replicas, m = opt.points / R;
  if (c.hits.size() != R) throw std::invalid_argument("packing fraction: sobol counts have one entry per replica");
  std::vector<double> mean(R);
  for (std::size_t r = 0; r < R; ++r) mean[r] = double(c.hits[r]) / double(m);
  // Mean and standard error of R independent, equally weighted replicas.
  double sum = 0.0;
  for (double v : mean) sum += v;
  const double phi = sum / double(R);
  double ss = 0.0;
  for (double v : mean) ss += (v - phi) * (v - phi);
  res.points = R * m;
  res.phi = phi;
  res.phi_err = std::sqrt(ss / double(R - 1) / double(R));
  return res;
}

PhiResult measure_phi(const System& s, const PhiOptions& opt) { return phi_from_counts(count_phi(s, opt, 0, 1), opt); }

}  // namespace gp
