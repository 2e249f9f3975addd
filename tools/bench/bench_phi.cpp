// Benchmark of the Monte Carlo packing fraction (measure_phi) on a scene of
// about 100,000 particles: 27 spherical grains (radius 9 d, cut from an fcc
// solid at the paper's number density 1.23 / d^3, each ~3,750 particles and
// its own grain id) on a simple cubic lattice of grains, shifted so that
// grains straddle the periodic faces; and the same particles with no grain
// ids (spheres only). Times measure_phi (index build + sampling) at 1e6 and
// 1e7 points, 1 and 2 threads, random and sobol; prints ns per point.
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>

#include "core/measure/packing_fraction.hpp"
#include "core/measure/solid_index.hpp"
#include "core/system/system.hpp"

namespace {

gp::System grain_scene() {
  const double R = 9.0, spacing = 2 * R + 1.0;
  const int g = 3;
  gp::System s;
  s.box = gp::Box::cube(g * spacing);
  const double a = std::cbrt(4.0 / 1.23);  // fcc cube edge at number density 1.23 / d^3
  const gp::Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  const int m = int(std::ceil(R / a)) + 1;
  std::int64_t id = 1;
  int grain = 1;
  for (int gz = 0; gz < g; ++gz)
    for (int gy = 0; gy < g; ++gy)
      for (int gx = 0; gx < g; ++gx, ++grain) {
        // grain centres offset by 3 d so that the outer grains cross the faces
        const gp::Vec3 c{gx * spacing + 3.0, gy * spacing + 3.0, gz * spacing + 3.0};
        for (int k = -m; k <= m; ++k)
          for (int j = -m; j <= m; ++j)
            for (int i = -m; i <= m; ++i)
              for (const gp::Vec3& b : basis) {
                const gp::Vec3 r = a * gp::Vec3{i + b.x, j + b.y, k + b.z};
                if (gp::norm(r) > R) continue;
                gp::Vec3 x = c + r;
                std::array<int, 3> img{0, 0, 0};
                s.box.wrap(x, img);
                s.particles.add(id++, x, grain);
              }
      }
  return s;
}

// Process CPU time (all threads): on a shared, loaded machine the wall time
// includes waiting for a core; cpu_s / points is the work per point.
double cpu_seconds() { return double(std::clock()) / CLOCKS_PER_SEC; }

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void run(const char* name, const gp::System& s) {
  {
    const auto t0 = std::chrono::steady_clock::now();
    const gp::SolidIndex idx(s);
    std::printf(
        "%s: %zu particles, %zu hulls, box %.1f^3, %zu bins (%zu full), %zu sphere and %zu hull entries, "
        "index build %.3f s (%d threads)\n",
        name, s.size(), idx.hulls(), s.box.lx, idx.bins(), idx.full_bins(), idx.sphere_entries(), idx.hull_entries(),
        seconds_since(t0), omp_get_max_threads());
  }
  std::printf("%-8s %-7s %9s %8s %10s %8s %12s %10s %12s\n", "sampler", "threads", "points", "total_s", "ns/point",
              "cpu_s", "cpu_ns/point", "phi", "phi_err");
  for (auto sm : {gp::PhiOptions::Sampler::random, gp::PhiOptions::Sampler::sobol})
    for (std::size_t n : {std::size_t(1'000'000), std::size_t(10'000'000)})
      for (int threads : {1, 2}) {
        omp_set_num_threads(threads);
        gp::PhiOptions o;
        o.points = n;
        o.sampler = sm;
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = cpu_seconds();
        const gp::PhiResult r = gp::measure_phi(s, o);
        const double t = seconds_since(t0), c = cpu_seconds() - c0;
        std::printf("%-8s %-7d %9zu %8.3f %10.1f %8.3f %12.1f %10.6f %12.3e\n",
                    sm == gp::PhiOptions::Sampler::random ? "random" : "sobol", threads, n, t, 1e9 * t / double(n), c,
                    1e9 * c / double(n), r.phi, r.phi_err);
      }
}

}  // namespace

int main() {
  gp::System s = grain_scene();
  run("grains", s);
  for (auto& g : s.particles.grain) g = 0;
  run("spheres", s);
  return 0;
}
