#pragma once
// Packing fraction phi by Monte Carlo integration (paper Sec. 3.1): points
// in the periodic cell count as solid when they lie inside a particle
// (diameter model.d) or inside the convex hull of a grain; phi is the solid
// fraction. Hulls include the internal gaps of a grain, and overlapping
// particles are not counted twice.
//
// Two samplers:
//  - random: independent uniform points from a counter-based generator
//    (point i depends only on seed and i); error = binomial standard error
//    sqrt(phi (1 - phi) / N).
//  - sobol: R = replicas independent Cranley-Patterson rotations of the
//    first N/R points of the 3-d Sobol sequence; phi is the mean of the
//    replica means, error = their standard deviation / sqrt(R).
// The result depends on the seed only: the same bits for any number of
// OpenMP threads (verdicts are counted as integers per replica).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gp {

struct System;

struct PhiOptions {
  std::size_t points = 10'000'000;  // total sample points (the paper: 1e7)
  enum class Sampler { random, sobol } sampler = Sampler::random;
  std::uint64_t seed = 1;
  std::size_t replicas = 16;  // sobol only: independent random shifts (>= 2)
  double bin_width = 1.0;     // cell-grid bin edge, units of model.d (speed only, never the result)
};

struct PhiResult {
  double phi = 0.0;             // solid volume fraction
  double phi_err = 0.0;         // one standard error of phi
  std::size_t points = 0;       // points actually used (sobol: replicas * floor(points / replicas))
  std::size_t hulls = 0;        // grains that contributed a convex hull
  std::size_t flat_grains = 0;  // grains with fewer than 4 non-coplanar particles (hull of zero volume)
};

// Throws std::invalid_argument on bad options (no points, d <= 0, replicas < 2, ...).
PhiResult measure_phi(const System& s, const PhiOptions& opt = {});

// phi split over the ranks of a group: each counts the solid points of its
// share (share k of `shares`: a contiguous range of each replica's point
// indices), the group adds the counts (integers: exact in any order) and
// phi_from_counts gives the bits measure_phi gives in one process.
struct PhiCounts {
  std::vector<std::uint64_t> hits;  // solid points, one per replica (random: one)
  std::size_t hulls = 0, flat_grains = 0;
};
PhiCounts count_phi(const System& s, const PhiOptions& opt, int share, int shares);
PhiResult phi_from_counts(const PhiCounts& counts, const PhiOptions& opt);

}  // namespace gp
