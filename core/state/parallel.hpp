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
}
