#pragma once
// The communication of a domain decomposition counted without running it
// (no MPI in here): for a system, a processor grid and a communication
// distance, what each rank owns, the ghosts it holds and what it sends, by
// the ownership and ghost rules the decomposition runs (SubBoxes,
// domain/grid.hpp). tools/bench/bench_comm prints these for scenes and rank
// counts no machine here can run; tests/test_domain_traffic.cpp checks them
// against a decomposition's own counts under mpirun.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "domain/grid.hpp"

namespace gp {

// What a ghost costs: each step the owner sends its position and velocity
// (forward communication, six doubles); at each contact-list build the
// ghosts are chosen afresh, a record of key, position and velocity (seven).
inline constexpr std::size_t forward_bytes_per_ghost = 6 * sizeof(double);
inline constexpr std::size_t build_bytes_per_ghost = 7 * sizeof(double);

struct RankTraffic {
  std::size_t owned = 0;        // particles in its sub-box
  std::size_t ghosts = 0;       // copies of other ranks' particles it holds
  std::size_t ghost_sends = 0;  // copies of its particles that other ranks hold
  int send_to = 0;              // ranks it sends to each step
  int recv_from = 0;            // ranks it receives from each step
  std::uint64_t forward_bytes() const { return forward_bytes_per_ghost * ghost_sends; }
};

// One entry per rank of `grid`, for the system as it is (its positions
// and box).
std::vector<RankTraffic> count_traffic(const System& s, const ProcessorGrid& grid, double r_comm);

}  // namespace gp
