#pragma once
// Bond-strain statistics: the distribution of e = (r - r0)/r0 over all bonds
// (each bond once), as in the paper's Figs. 7-8 (log-spaced histograms of
// |e|, compression and tension apart) and its appendix on moments (mean,
// RMS and maximum strain), plus the fraction of plastically activated bonds.
//
// Strains are dimensionless. Every histogram keeps what falls below its
// lowest edge in `underflow` and at or above its highest edge in `overflow`,
// so its counts always add up to the number of bonds it was given. Bins are
// half-open, [edge[k], edge[k+1]).
//
// The same for any thread count and memory order: counts are integers, and
// the sums are exact sums of each bond's terms (core/forces/exact_sum.hpp).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gp {

struct System;

struct StrainHistogramOptions {
  // Log-spaced bins in |e| for compression (e < 0) and tension (e >= 0).
  std::size_t log_bins = 60;  // 10 per decade over the default range
  double log_min = 1e-6;      // lowest edge, > 0
  double log_max = 1.0;       // highest edge, > log_min
  // Linear bins in the signed strain e.
  std::size_t linear_bins = 100;
  double linear_min = -0.1;
  double linear_max = 0.1;
};

struct StrainHistogram {
  std::vector<double> edges;          // bins + 1 edges, increasing
  std::vector<std::uint64_t> counts;  // bins
  std::uint64_t underflow = 0;        // value < edges.front()
  std::uint64_t overflow = 0;         // value >= edges.back()

  std::uint64_t total() const;
  // The bin of a value: -1 for underflow, bins() for overflow. Decided by
  // comparison with `edges`, so a value on an edge goes to the bin above it.
  std::ptrdiff_t bin_of(double value) const;
  std::size_t bins() const { return counts.size(); }

  static StrainHistogram log_spaced(double lo, double hi, std::size_t bins);
  static StrainHistogram linear(double lo, double hi, std::size_t bins);
};

struct BondStrainStats {
  std::uint64_t bonds = 0;
  std::uint64_t compression_bonds = 0;  // e < 0
  std::uint64_t tension_bonds = 0;      // e >= 0 (e = 0 exactly counts here, in the underflow)
  std::uint64_t plastic_bonds = 0;      // bonds whose e_p has ever moved
  double frac_plastic = 0.0;            // plastic_bonds / bonds (0 without bonds)
  double mean = 0.0;                    // mean of e (signed; the paper's Fig. 11a shows |mean|)
  double mean_abs = 0.0;                // mean of |e|
  double rms = 0.0;                     // sqrt(mean of e^2)
  double max = 0.0;                     // max |e|
  StrainHistogram compression;          // |e| of bonds with e < 0, log-spaced
  StrainHistogram tension;              // e of bonds with e >= 0, log-spaced
  StrainHistogram linear;               // signed e, linear bins
};

// Throws std::invalid_argument for bad histogram ranges.
BondStrainStats bond_strain_stats(const System& s, const StrainHistogramOptions& o = {});

}  // namespace gp
