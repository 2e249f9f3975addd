// The production workload of the simulator core (issue 2): a bulk amorphous
// bonded solid (bonds within 1.5 d, about 15 per particle) of side 32 d
// (about 40,000 particles), compressed at a per-edge true strain rate of
// 1e-4 with eps_p = 0.05 for 2,000 steps at dt = 0.1. Reports ns per
// particle-step for elastic bonds only, bonds + plasticity and the full
// model, on 1 and 2 threads, and the share of contact-list rebuilds; then
// the cost of the thread-count-independent bond rows against a half list.
//   bench_core [side=32] [steps=2000] [model=all|elastic|plastic|full|paths|scaling|fusion|tally] [threads=1,2]
// With a model named, only that model runs (at the given thread count, or 1
// and 2), without the force-call comparisons: the form to profile. "paths"
// runs only the force-call comparisons, "scaling" only the in-process
// comparison of 1 and 2 threads, "fusion" only that of
// stepping one step at a time against Integrator::run (and, with the
// explosion guard, its fused starts as passes against folded into the
// force call), "tally" only the cost of a tallied force call (a thermo row).
// The models' runs are guarded, as md's and jobs' are. GP_BENCH_DATA=FILE
// runs a scene read from a data file instead of the solid (the grain
// workload: a packing of 64 grains of R = 3 d); GP_BENCH_STRETCH=k runs the
// models' steps in stretches of k steps, as a job's between rows. GP_BENCH_REPLICATE=r repeats the solid
// r x r x r times (r = 2: 322,440 particles; r = 5: 5,038,125, the paper's size); with
// GP_BENCH_WRITE=FILE it writes that solid as a data file and stops.
// GP_BENCH_ROUNDS=k sets the rounds of "scaling" (40 when run alone, else 15) and of "fusion" (15).
// "scaling" also pins one thread to each of the first two CPUs in every
// round, for two threads' efficiency against both CPUs' own speeds, and
// times a cache line's trip between the two CPUs before and after.
#include <omp.h>

#include <pthread.h>
#include <sched.h>
#include <sys/utsname.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "campaign/cli/mpi_world.hpp"
#include "core/backend/backend.hpp"
#include "core/build/bulk_solid.hpp"
#include "core/build/replicate.hpp"
#include "core/cpu/forces.hpp"
#include "core/integrate/explosion_guard.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/io/lammps_data.hpp"
#include "core/measure/thermo.hpp"
#include "core/system/system.hpp"
#include "domain/decomposition.hpp"

using namespace gp;
using clk = std::chrono::steady_clock;

namespace {

struct Result {
  double ns_per_particle_step;
  double rebuild_share;
  std::uint64_t builds;
  std::uint64_t exact_checks;  // passes of the rebuild check the drift bound did not spare
};

// Under mpirun: the domain decomposition over the world's ranks (else null:
// the CPU layer).
const Backend* decomposed = nullptr;

// The workload's integrator: eps_p 0.05, dt 0.1, compaction at 1e-4 per
// tau, set up and stepped 20 times to warm the caches.
Integrator compaction(System& s, const Effects& fx) {
  s.effects = fx;
  s.model.eps_p = 0.05;
  Integrator integ;
  integ.backend = decomposed;
  integ.dt = 0.1;
  integ.deformation.reference = s.box;
  integ.deformation.t_reference = s.time;
  integ.deformation.compaction = StrainSchedule::constant(1e-4);
  integ.setup(s);
  for (int k = 0; k < 20; ++k) integ.step(s, false);
  return integ;
}

// Guarded, as md and jobs run; in one stretch (as md without --thermo) or,
// with `stretch` > 0, in stretches of that many steps whose last step is
// untallied but for the run's last (as a job's stretches between rows).
Result run(System s, const Effects& fx, int threads, int steps, int stretch) {
  omp_set_num_threads(threads);
  Integrator integ = compaction(s, fx);
  const ExplosionGuard guard(s);
  const std::uint64_t b0 = s.contacts.builds, c0 = integ.exact_checks;
  const double bs0 = s.contacts.build_seconds;
  const auto t0 = clk::now();
  if (stretch <= 0) integ.run(s, steps, &guard);
  for (int done = 0; stretch > 0 && done < steps;) {
    const int k = std::min(stretch, steps - done);
    done += k;
    integ.run(s, k, &guard, done == steps);
  }
  const double secs = std::chrono::duration<double>(clk::now() - t0).count();
  return {1e9 * secs / (double(steps) * double(s.size())), (s.contacts.build_seconds - bs0) / secs,
          s.contacts.builds - b0, integ.exact_checks - c0};
}

// The alternative the rows replace: each bond once (i < j), forces scattered
// to both ends. Serial (with threads it would need atomics or colouring, and
// its sums would depend on the partition). Same arithmetic per bond as the
// elastic damped kernel.
double half_list_ns(System& s, int reps) {
  const std::vector<BondPair> pairs = s.bonds.pairs();
  std::vector<std::uint32_t> bi(pairs.size()), bj(pairs.size());
  std::vector<double> r0(pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    bi[k] = pairs[k].i;
    bj[k] = pairs[k].j;
    r0[k] = pairs[k].r0;
  }
  const PeriodicImage<false> image(s.box);
  std::vector<Vec3>& x = s.particles.x;
  std::vector<Vec3>& v = s.particles.v;
  std::vector<Vec3>& f = s.particles.f;
  const auto t0 = clk::now();
  for (int r = 0; r < reps; ++r) {
    for (Vec3& fi : f) fi = {0, 0, 0};
    for (std::size_t k = 0; k < bi.size(); ++k) {
      const std::uint32_t i = bi[k], j = bj[k];
      const Vec3 d = image(x[j] - x[i]);
      const double rr = std::sqrt(norm2(d));
      const double F = (rr - r0[k]) + dot(d, v[j] - v[i]) / rr;
      const Vec3 fv = (F / rr) * d;
      f[i] += fv;
      f[j] -= fv;
    }
  }
  return 1e9 * std::chrono::duration<double>(clk::now() - t0).count() / (double(reps) * double(s.size()));
}

// Force calls alone, BondPath::rows against BondPath::once (each bond
// once), alternating, best of 15 rounds of 10 calls (the VM's noise is
// one-sided, so the best round is the least disturbed).
std::pair<double, double> paths_ns(System s, const Effects& fx) {
  s.effects = fx;
  s.model.eps_p = 0.05;
  if (fx.contacts) s.contacts.build(s.particles, &s.bonds, s.box);
  double best[2] = {1e30, 1e30};
  for (int round = 0; round < 15; ++round)
    for (int path = 0; path < 2; ++path) {
      const auto t0 = clk::now();
      for (int r = 0; r < 10; ++r) cpu_forces(s, {false, path == 0 ? BondPath::rows : BondPath::once});
      best[path] = std::min(best[path],
                            1e9 * std::chrono::duration<double>(clk::now() - t0).count() / (10.0 * double(s.size())));
    }
  return {best[0], best[1]};
}

// The machine's own ceiling for two threads: each thread runs the same
// arithmetic (16 independent multiply-add chains over registers, no memory
// traffic), so 2 threads do twice the work of 1 in the same time exactly
// when the two vCPUs are two whole cores for the moment. Returns the
// seconds of one block on `threads` threads.
double alu_block_seconds(int threads) {
  double sink = 0.0;
  const auto t0 = clk::now();
#pragma omp parallel num_threads(threads) reduction(+ : sink)
  {
    double a[16];
    for (int k = 0; k < 16; ++k) a[k] = 1.0 + 1e-9 * (k + omp_get_thread_num());
    for (long i = 0; i < 2000000; ++i)
#pragma GCC unroll 16
      for (int k = 0; k < 16; ++k) a[k] = a[k] * 0.9999999 + 1e-7;
    for (double x : a) sink += x;
  }
  const double secs = std::chrono::duration<double>(clk::now() - t0).count();
  if (sink == 0.0) std::printf("#\n");  // keeps the loop
  return secs;
}

struct Scaling {
  double one, two;          // ns per particle-step, best round of each (one: on either CPU)
  double alu_one, alu_two;  // seconds of one ALU block per thread, best round of each
  // One thread pinned to each of the first two CPUs in turn (when there are
  // two): the best round on each, and each round's efficiency of two
  // threads against the two CPUs' own speeds of the moment.
  bool pinned = false;
  int cpu[2] = {-1, -1};
  double line_ns[2] = {0, 0};  // line_one_way_ns before and after the rounds
  double on_cpu[2] = {1e30, 1e30};
  std::vector<double> efficiency;
};

// The first two CPUs this process may run on (-1 where there are fewer).
std::pair<int, int> first_two_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) != 0) return {-1, -1};
  int found[2] = {-1, -1}, k = 0;
  for (int c = 0; c < CPU_SETSIZE && k < 2; ++c)
    if (CPU_ISSET(c, &set)) found[k++] = c;
  return {found[0], found[1]};
}

// Runs f with the calling thread alone allowed on `cpu` (the OpenMP team's
// other threads keep their masks), then restores the mask.
template <class F>
void on_cpu(int cpu, F&& f) {
  cpu_set_t old, one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  const bool pinned = pthread_getaffinity_np(pthread_self(), sizeof old, &old) == 0 &&
                      pthread_setaffinity_np(pthread_self(), sizeof one, &one) == 0;
  f();
  if (pinned) pthread_setaffinity_np(pthread_self(), sizeof old, &old);
}

// How far apart the host has put two CPUs: the one-way time of a cache
// line between a thread pinned to each, as one atomic is handed back and
// forth 200,000 times (best of five). On this machine kind it moves by
// the minute, and with it the time two threads lose on the lines of their
// boundary (measured: docs/performance.md).
double line_one_way_ns(int cpu_a, int cpu_b) {
  struct alignas(128) Line {
    std::atomic<long> turn{0};
  };
  Line line;
  const long n = 200'000;
  double best = 1e30;
  for (int r = 0; r < 5; ++r) {
    line.turn.store(0);
    std::thread other([&] {
      on_cpu(cpu_b, [&] {
        for (long i = 0; i < n; ++i) {
          while (line.turn.load(std::memory_order_acquire) != 2 * i + 1) {
          }
          line.turn.store(2 * i + 2, std::memory_order_release);
        }
      });
    });
    double ns = 0.0;
    on_cpu(cpu_a, [&] {
      const auto t0 = clk::now();
      for (long i = 0; i < n; ++i) {
        line.turn.store(2 * i + 1, std::memory_order_release);
        while (line.turn.load(std::memory_order_acquire) != 2 * i + 2) {
        }
      }
      ns = 1e9 * std::chrono::duration<double>(clk::now() - t0).count() / double(2 * n);
    });
    other.join();
    best = std::min(best, ns);
  }
  return best;
}

// Whole steps of the full model, 1 and 2 threads in alternating rounds of
// 50 steps (one Integrator::run each, as jobs run the steps between rows:
// the last step of a round is tallied), best of `rounds` rounds each: the
// thread speed-up measured in
// one process, on one state (the VM's noise moves between processes by as
// much as the speed-up itself). Each round also times the ALU block, so
// the speed-up can be read against what the VM gave two threads then.
//
// The two vCPUs of this machine kind often run at different speeds for
// minutes (docs/performance.md), which bounds the speed-up of
// two threads over the faster one alone by 1 + slow / fast, whatever the
// code does. So where there are two CPUs each round runs one thread pinned
// to the first, then to the second, then two threads (unpinned, as jobs
// run): the two threads' efficiency is their rate against the sum of the
// two CPUs' one-thread rates of the same round, (1 / t2) / (1 / t1a +
// 1 / t1b), and twice that is the speed-up two equally fast CPUs would
// show. It counts as a loss of the code what two threads lose to each
// other (shared caches, the boundary's lines, waits), and a CPU slowed by
// the other's load as well.
Scaling scaling_ns(System s, int rounds) {
  Integrator integ = compaction(s, Effects::paper());  // on 2 threads: the team exists, unpinned
  Scaling out;
  const auto [cpu_a, cpu_b] = first_two_cpus();
  out.pinned = cpu_a >= 0 && cpu_b >= 0;
  out.cpu[0] = cpu_a;
  out.cpu[1] = cpu_b;
  if (out.pinned) out.line_ns[0] = line_one_way_ns(cpu_a, cpu_b);
  double best[2] = {1e30, 1e30}, alu[2] = {1e30, 1e30};
  const int steps = 50;
  auto timed_round = [&](int threads) {
    omp_set_num_threads(threads);
    integ.step(s, false);  // wake the threads
    const auto t0 = clk::now();
    integ.run(s, steps);  // as jobs run their stretches
    const double ns = 1e9 * std::chrono::duration<double>(clk::now() - t0).count() / (double(steps) * double(s.size()));
    const int t = threads - 1;
    best[t] = std::min(best[t], ns);
    alu[t] = std::min(alu[t], alu_block_seconds(threads));
    return ns;
  };
  for (int round = 0; round < rounds; ++round) {
    if (!out.pinned) {
      timed_round(1);
      timed_round(2);
      continue;
    }
    double t1[2];
    for (int k = 0; k < 2; ++k) on_cpu(out.cpu[k], [&] { t1[k] = timed_round(1); });
    for (int k = 0; k < 2; ++k) out.on_cpu[k] = std::min(out.on_cpu[k], t1[k]);
    const double t2 = timed_round(2);
    out.efficiency.push_back((1.0 / t2) / (1.0 / t1[0] + 1.0 / t1[1]));
  }
  if (out.pinned) out.line_ns[1] = line_one_way_ns(cpu_a, cpu_b);
  out.one = best[0];
  out.two = best[1];
  out.alu_one = alu[0];
  out.alu_two = alu[1];
  return out;
}

// Whole steps of the full model, stepped one at a time against
// Integrator::run (the end of each step fused with the start of the next,
// as jobs run stretches between rows), alternating rounds of 50 steps, best
// of `rounds` each.
// The guarded runs twice: each fused start as a pass of its own, and folded
// into the next force call (Integrator::FoldStarts), whichever this size
// would choose.
struct Fusion {
  double stepped, fused, guarded, folded;  // ns per particle-step, best round of each
  std::size_t step_bytes;
};
Fusion fusion_ns(System s, int threads, int rounds) {
  omp_set_num_threads(threads);
  Integrator integ = compaction(s, Effects::paper());
  const ExplosionGuard guard(s);
  double best[4] = {1e30, 1e30, 1e30, 1e30};
  const int steps = 50;
  for (int round = 0; round < rounds; ++round)
    for (int path = 0; path < 4; ++path) {
      integ.fold_starts = path == 2   ? Integrator::FoldStarts::never
                          : path == 3 ? Integrator::FoldStarts::always
                                      : Integrator::FoldStarts::beyond_cache;
      const auto t0 = clk::now();
      if (path == 0)
        for (int k = 0; k < steps; ++k) integ.step(s, k + 1 == steps);  // run() tallies its last
      else integ.run(s, steps, path >= 2 ? &guard : nullptr);
      best[path] = std::min(best[path], 1e9 * std::chrono::duration<double>(clk::now() - t0).count() /
                                            (double(steps) * double(s.size())));
    }
  return {best[0], best[1], best[2], best[3], Integrator::step_bytes(s)};
}

// The clock each of `threads` threads runs at, all at once: a chain of
// dependent integer adds retires one add per cycle, so adds per second is
// the cycle rate. On this VM the rate of a vCPU changes from minute to
// minute (docs/performance.md), so the benchmark prints it
// before and after its runs. x86-64 only (elsewhere: empty).
std::vector<double> clocks_ghz(int threads, long adds) {
  std::vector<double> ghz;
#if defined(__x86_64__)
  ghz.assign(std::size_t(threads), 0.0);
#pragma omp parallel num_threads(threads)
  {
    const long n = adds;
    long x = 0;
    const auto t0 = clk::now();
    for (long i = 0; i < n; ++i) asm volatile("add $1, %0" : "+r"(x));
    const double seconds = std::chrono::duration<double>(clk::now() - t0).count();
    ghz[std::size_t(omp_get_thread_num())] = double(n) / seconds / 1e9;
  }
#endif
  return ghz;
}

void print_clocks(const char* when) {
  const std::vector<double> ghz = clocks_ghz(std::min(2, omp_get_num_procs()), 200'000'000);
  if (ghz.empty()) return;
  std::printf("# clock %s (dependent adds, one per cycle, on %zu thread%s at once):", when, ghz.size(),
              ghz.size() == 1 ? "" : "s");
  for (std::size_t t = 0; t < ghz.size(); ++t) std::printf("%s %.2f", t ? "," : "", ghz[t]);
  std::printf(" GHz\n");
}

}  // namespace

// A thermo row's force call (tallied: energies and virial, walking every
// row) against the untallied calls of the other steps, by each bond once and
// by every row, full model, alternating, best of 15 rounds of 10 calls:
// what a row costs beyond a step's force call.
struct TallyCost {
  double once, rows, tallied;  // ns per particle
};
TallyCost tally_ns(System s) {
  s.effects = Effects::paper();
  s.model.eps_p = 0.05;
  s.contacts.build(s.particles, &s.bonds, s.box);
  double best[3] = {1e30, 1e30, 1e30};
  for (int round = 0; round < 15; ++round)
    for (int k = 0; k < 3; ++k) {
      const auto t0 = clk::now();
      for (int r = 0; r < 10; ++r) cpu_forces(s, {k == 2, k == 0 ? BondPath::once : BondPath::rows});
      best[k] =
          std::min(best[k], 1e9 * std::chrono::duration<double>(clk::now() - t0).count() / (10.0 * double(s.size())));
    }
  return {best[0], best[1], best[2]};
}

int bench(int argc, char** argv, const gp::cli::World& world) {
  const double side = argc > 1 ? std::atof(argv[1]) : 32.0;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 2000;
  const std::string only = argc > 3 ? argv[3] : "all";
  const int only_threads = argc > 4 ? std::atoi(argv[4]) : 0;
  if (only != "all" && only != "elastic" && only != "plastic" && only != "full" && only != "paths" &&
      only != "scaling" && only != "fusion" && only != "tally") {
    std::fprintf(stderr,
                 "bench_core: model must be all, elastic, plastic, full, paths, scaling, fusion or tally, not '%s'\n",
                 only.c_str());
    return 2;
  }
  utsname u{};
  uname(&u);
  std::printf("# bench_core: bulk solid side %g d, %d steps, rate 1e-4, eps_p 0.05, dt 0.1\n", side, steps);
  std::printf("# host %s, %s %s, %d hardware threads\n", u.nodename, u.sysname, u.machine, omp_get_num_procs());
  const auto tb = clk::now();
  // GP_BENCH_SOLID=FILE.data keeps the built solid between runs (building
  // the 40k solid takes a minute); r0 is re-read as the distance at load,
  // which is how the solid was bonded.
  const char* cache = std::getenv("GP_BENCH_SOLID");
  if (world.mpi) {
    // every rank holds the scene (the decomposition's start): read, never built
    // by each (nor written by several at once); the models' runs alone
    const char* file = std::getenv("GP_BENCH_DATA") ? std::getenv("GP_BENCH_DATA") : cache;
    if (!file || !std::filesystem::exists(file)) {
      std::fprintf(stderr, "bench_core: under mpirun give GP_BENCH_SOLID or GP_BENCH_DATA, an existing data file\n");
      return 2;
    }
    if (only != "elastic" && only != "plastic" && only != "full") {
      std::fprintf(stderr, "bench_core: under mpirun the models' runs alone: model elastic, plastic or full\n");
      return 2;
    }
  }
  // GP_BENCH_DATA=FILE.data runs that scene instead (a packing of grains:
  // `grainpress build packing`), with the bonds' r0 and e_p it records
  const char* data = std::getenv("GP_BENCH_DATA");
  System s;
  if (data) {
    if (!std::filesystem::exists(data)) {
      std::fprintf(stderr, "bench_core: GP_BENCH_DATA: no such file '%s'\n", data);
      return 2;
    }
    s = read_lammps_data(data);
    std::printf("# read %zu particles, %zu bonds from %s (GP_BENCH_DATA: this scene, not the bulk solid)\n", s.size(),
                s.bonds.count(), data);
  } else if (cache && std::filesystem::exists(cache)) {
    s = read_lammps_data(cache);
    std::printf("# read %zu particles, %zu bonds from %s\n", s.size(), s.bonds.count(), cache);
  } else {
    BuildReport rep;
    s = bulk_solid(side, 1, &rep);
    std::printf("# built %zu particles, %zu bonds (%.2f per particle) in %.1f s\n", rep.particles, rep.bonds,
                rep.bonds_per_particle, std::chrono::duration<double>(clk::now() - tb).count());
    if (cache) write_lammps_data(s, cache);
  }
  // GP_BENCH_REPLICATE=r runs the solid repeated r x r x r times
  if (const char* rep = std::getenv("GP_BENCH_REPLICATE"); rep && std::atoi(rep) > 1) {
    s = replicated(s, std::atoi(rep));
    std::printf("# replicated %d x %d x %d: %zu particles, %zu bonds\n", std::atoi(rep), std::atoi(rep), std::atoi(rep),
                s.size(), s.bonds.count());
    // GP_BENCH_WRITE=FILE.data writes the replicated solid (for `grainpress md` on it) and stops
    if (const char* out = std::getenv("GP_BENCH_WRITE")) {
      if (world.rank == 0) write_lammps_data(s, out);
      std::printf("# wrote %s\n", out);
      return 0;
    }
  }
  // GP_BENCH_STRETCH=k runs the models' steps in stretches of k, as a job does between rows (64 for these sizes)
  const int stretch = std::getenv("GP_BENCH_STRETCH") ? std::atoi(std::getenv("GP_BENCH_STRETCH")) : 0;
  if (stretch > 0) std::printf("# in stretches of %d steps, untallied but for the last\n", stretch);
  s.sort_spatially();  // as every job does before it runs (campaign/run/jobs.cpp)
  std::unique_ptr<DomainBackend> domain;
  if (world.mpi) {
    domain = std::make_unique<DomainBackend>(MPI_COMM_WORLD);
    decomposed = domain.get();
    std::printf(
        "# decomposed over %d ranks (grid %s, communication distance %g d); ns per particle-step of the "
        "whole system's particles over the wall time\n",
        world.size, domain->grid_for(s).text().c_str(), communication_distance(s));
  }
  print_clocks("before");
  Effects elastic{};
  elastic.bonds = true;
  elastic.damping = true;
  Effects plastic = elastic;
  plastic.plasticity = true;
  const Effects full = Effects::paper();
  std::printf("%-22s %8s %16s %14s %8s %8s\n", "model", "threads", "ns/particle-step", "rebuild share", "builds",
              "checks");
  double one[3] = {0, 0, 0};
  const Effects models[3] = {elastic, plastic, full};
  const char* names[3] = {"elastic bonds+damping", "bonds+plasticity", "full model"};
  const char* keys[3] = {"elastic", "plastic", "full"};
  for (int m = 0; m < 3; ++m)
    for (int t : {1, 2}) {
      if (only != "all" && only != keys[m]) continue;  // "paths": none
      if (only_threads > 0 && t != only_threads) continue;
      const Result r = run(s, models[m], t, steps, stretch);
      if (t == 1) one[m] = r.ns_per_particle_step;
      std::printf("%-22s %8d %16.2f %13.1f%% %8llu %8llu", names[m], t, r.ns_per_particle_step, 100 * r.rebuild_share,
                  static_cast<unsigned long long>(r.builds), static_cast<unsigned long long>(r.exact_checks));
      if (t == 2 && one[m] > 0) std::printf("   speed-up %.2fx", one[m] / r.ns_per_particle_step);
      std::printf("\n");
    }
  if (only == "scaling" || only == "all") {
    // alone, more rounds: more chances of undisturbed ones; GP_BENCH_ROUNDS=k
    // sets them (fewer for the larger replicated solids)
    int rounds = only == "scaling" ? 40 : 15;
    if (const char* r = std::getenv("GP_BENCH_ROUNDS"); r && std::atoi(r) > 0) rounds = std::atoi(r);
    const Scaling sc = scaling_ns(s, rounds);
    std::printf(
        "# full model, whole steps, 1 and 2 threads alternating in one process, best of %d rounds of 50: "
        "%.2f and %.2f ns/particle-step, speed-up %.2fx\n",
        rounds, sc.one, sc.two, sc.one / sc.two);
    std::printf("# the VM's ceiling in the same rounds: a compute-only loop on 2 threads does %.2fx the work of 1\n",
                2.0 * sc.alu_one / sc.alu_two);
    if (sc.pinned && !sc.efficiency.empty()) {
      std::vector<double> e = sc.efficiency;
      std::sort(e.begin(), e.end());
      const double median = e.size() % 2 ? e[e.size() / 2] : 0.5 * (e[e.size() / 2 - 1] + e[e.size() / 2]);
      std::printf("# a cache line from CPU %d to CPU %d, one way: %.0f ns before the rounds, %.0f after\n", sc.cpu[0],
                  sc.cpu[1], sc.line_ns[0], sc.line_ns[1]);
      std::printf(
          "# one thread pinned to CPU %d and to CPU %d in each round: best %.2f and %.2f ns/particle-step; "
          "2 threads against the sum of the two CPUs' rates of the same round, efficiency median %.3f "
          "(quartiles %.3f-%.3f; the best round's pair %.3f): a speed-up of %.2fx on two equally fast "
          "CPUs\n",
          sc.cpu[0], sc.cpu[1], sc.on_cpu[0], sc.on_cpu[1], median, e[e.size() / 4], e[(3 * e.size()) / 4],
          (1.0 / sc.two) / (1.0 / sc.on_cpu[0] + 1.0 / sc.on_cpu[1]), 2.0 * median);
    }
  }
  if (only == "fusion" || only == "all")
    for (int t : {1, 2}) {
      if (only_threads > 0 && t != only_threads) continue;
      int rounds = 15;
      if (const char* env = std::getenv("GP_BENCH_ROUNDS"); env && std::atoi(env) > 0) rounds = std::atoi(env);
      const Fusion r = fusion_ns(s, t, rounds);
      std::printf(
          "# full model, %d thread%s, whole steps one at a time against runs of 50 (each step's end fused with "
          "the next one's start), alternating, best of %d: %.2f and %.2f ns/particle-step, %.3fx; "
          "runs with the explosion guard, as jobs run them, with each fused start a pass of its own: "
          "%.2f, %.3fx; folded into the next force call: %.2f, %.3fx (a step's data %.1f MB: "
          "runs fold above %.1f)\n",
          t, t == 1 ? "" : "s", rounds, r.stepped, r.fused, r.stepped / r.fused, r.guarded, r.stepped / r.guarded,
          r.folded, r.stepped / r.folded, double(r.step_bytes) / 1e6, double(fold_beyond_bytes) / 1e6);
    }
  if (only == "tally" || only == "all" || only == "paths")
    for (int t : {1, 2}) {
      if (only_threads > 0 && t != only_threads) continue;
      omp_set_num_threads(t);
      const TallyCost c = tally_ns(s);
      std::printf(
          "# tallied force call (a thermo row), full model, %d thread%s, best of 15 alternating rounds: "
          "%.2f ns/particle, against untallied %.2f by every row (+%.1f%%) and %.2f by each bond once "
          "(+%.1f%%)\n",
          t, t == 1 ? "" : "s", c.tallied, c.rows, 100 * (c.tallied / c.rows - 1), c.once,
          100 * (c.tallied / c.once - 1));
    }
  if (only != "all" && only != "paths") {
    print_clocks("after");
    return 0;
  }
  omp_set_num_threads(1);
  const int reps = 50;
  const double half = half_list_ns(s, reps);
  std::printf(
      "# force call alone, 1 thread, best of 15 alternating rounds: every row (each bond twice) "
      "against each bond once\n");
  for (int m = 0; m < 3; ++m) {
    const auto [rows, once] = paths_ns(s, models[m]);
    std::printf("#   %-22s rows %7.2f ns/particle, once %7.2f ns/particle (%.2fx)\n", names[m], rows, once,
                rows / once);
  }
  std::printf(
      "# bond force loop of a serial half list that scatters to both ends (elastic, damped): "
      "%.2f ns/particle\n",
      half);
  // Shared trajectories (issue 7): the trunk job watches its bond strain on
  // every force call. Force calls of the full model without and with the
  // watch, alternating, best of 5 (the VM's noise is one-sided).
  {
    System w = s;
    w.effects = full;
    w.model.eps_p = 0.05;
    w.contacts.build(w.particles, &w.bonds, w.box);
    double best[2] = {1e30, 1e30};
    for (int rep = 0; rep < 5; ++rep)
      for (int on = 0; on < 2; ++on) {
        w.watch_bond_strain = on != 0;
        const auto t0 = clk::now();
        for (int r = 0; r < 20; ++r) compute_forces(w, false);
        best[on] = std::min(best[on],
                            1e9 * std::chrono::duration<double>(clk::now() - t0).count() / (20.0 * double(w.size())));
      }
    std::printf("# strain watch, 1 thread, full-model force call: %.2f ns/particle without, %.2f with (+%.1f%%)\n",
                best[0], best[1], 100 * (best[1] / best[0] - 1));
  }
  print_clocks("after");
  return 0;
}

int main(int argc, char** argv) {
  // under mpirun (bench_core's models over the domain decomposition) rank 0 prints
  const gp::cli::World world = gp::cli::World::start();
  if (world.rank > 0 && !std::freopen("/dev/null", "w", stdout)) return 1;
  int rc = 1;
  try {
    rc = bench(argc, argv, world);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_core (rank %d): %s\n", world.rank, e.what());
    if (world.mpi) MPI_Abort(MPI_COMM_WORLD, 1);
  }
  world.finish();
  return rc;
}
