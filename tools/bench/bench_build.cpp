// Time to build the paper's kind of scene: a jammed packing of N grains of
// radius R (default 1,024 grains of R = 4 d), from scratch: grain templates,
// the DEM sphere packing, placement and expansion, bonds.
//   bench_build [N] [R] [seed]
// Prints wall and CPU seconds, particle and bond counts, phi (hull of R).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>

#include "core/build/grain_packing.hpp"

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::size_t(std::atol(argv[1])) : 1024;
  const double R = argc > 2 ? std::atof(argv[2]) : 4.0;
  const std::uint64_t seed = argc > 3 ? std::uint64_t(std::atoll(argv[3])) : 1;
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  gp::GrainPackingReport r;
  const gp::System s = gp::grain_packing(n, R, seed, &r);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
  std::printf(
      "bench_build: %zu grains of R = %g d: %zu particles, %zu bonds (%.3f per particle), "
      "DEM phi %.4f, expansion %.5f, phi (hulls of R) %.4f\n",
      n, R, s.size(), s.bonds.count(), r.bonds_per_particle, r.dem_phi, r.expansion, r.phi);
  std::printf("bench_build: %.2f s wall, %.2f s CPU (all threads)\n", wall, cpu);
  return 0;
}
