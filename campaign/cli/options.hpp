#pragma once
// Checks shared by every numeric option of the subcommands (issue 25, item
// 9): a value is refused, with the option and the value named and exit
// status 2 (main.cpp: every usage error, like every other bad input), unless
// it is a finite number in the stated range, or a whole number in the
// stated range for counts. CLI11's own NonNegativeNumber, PositiveNumber and
// Range let NaN through (every comparison with NaN is false), and an
// unsigned option takes "-1" as 2^64 - 1; these do not.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <limits>
#include <string>

namespace gp::cli {

// A finite number x with lo < x <= hi (`lo_open`) or lo <= x <= hi.
CLI::Validator finite_range(double lo, double hi, bool lo_open = false);
inline CLI::Validator finite_number() {
  return finite_range(-std::numeric_limits<double>::max(), std::numeric_limits<double>::max());
}
inline CLI::Validator finite_positive(double hi = std::numeric_limits<double>::max()) {
  return finite_range(0.0, hi, true);
}
inline CLI::Validator finite_non_negative(double hi = std::numeric_limits<double>::max()) {
  return finite_range(0.0, hi);
}

// A whole number n (digits only, no sign, no exponent) with lo <= n <= hi.
CLI::Validator count(std::uint64_t lo, std::uint64_t hi);

// Bounds used by several subcommands.
constexpr std::uint64_t max_steps = 1'000'000'000'000'000;  // 1e15: years at a million steps a second
constexpr std::uint64_t max_threads = 1024;                 // OpenMP threads of one process
constexpr std::uint64_t max_ranks_per_job = 1u << 20;       // ranks of one job (--ranks-per-job)
constexpr std::uint64_t max_points = 1'000'000'000'000;     // 1e12 Monte Carlo points, as schemas/campaign.schema.json
constexpr std::uint64_t max_seed = std::numeric_limits<std::uint64_t>::max();

// Throws std::runtime_error if `value` is not finite: "<quantity> is <value>:
// <cause>". For measured results, so none is printed as NaN with exit 0.
void require_finite(const std::string& quantity, double value, const std::string& cause);
// The cause a non-finite measurement of a state read from a file most likely has.
inline const char* broken_state_cause() {
  return "the state is broken (overlapping particles, e.g. two at the same place, or a bond of zero length)";
}

}  // namespace gp::cli
