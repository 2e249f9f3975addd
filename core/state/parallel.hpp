#pragma once
// When a loop over particles is worth a parallel region: below this many
// particles the fork and join of OpenMP threads (microseconds, far more on a
// loaded machine) costs more than the loop. Results never depend on it.
#include <cstddef>

namespace gp {
inline constexpr std::size_t parallel_min_particles = 4096;
// Particles per block of the deterministic reduction and of the threads'
// ranges (fixed, never derived from the thread count).
inline constexpr std::size_t force_block_size = 512;
// Above this many bytes of a step's data (x, v and f, the half list's bonds,
// the contact entries: Integrator::step_bytes) a step's start is folded
// into the next force call (Integrator::FoldStarts): the fold pays where x,
// v and f stream from memory and not where they stay in the caches
// (measured on the bench solid at 40k, 322k and 1.09M particles:
// docs/performance.md). The last-level cache one core sees on this machine
// kind is 32 MiB (the operating system reports the whole package's).
inline constexpr std::size_t fold_beyond_bytes = std::size_t(32) << 20;
}  // namespace gp
