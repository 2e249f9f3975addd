// The communication of one system decomposed over many ranks, counted
// without running in parallel (domain/traffic.hpp: the decomposition's own
// ownership and ghost rules), and a strong-scaling estimate from it.
//
//   bench_comm DATA [replicas=1,2,5] [ranks=2,4,8,16,32,64,128,256,512,1024]
//
// DATA: a LAMMPS data file (the 40k bulk solid of bench_core:
// GP_BENCH_SOLID=FILE bench_core writes it). Each replica count r repeats
// its positions r x r x r times (r = 2: 322k, r = 5: 5.0 million particles,
// the paper's size; positions only, as the counts need no more); the
// communication distance is the file's (longest bond or contact range plus
// two skins, the skin given by GP_COMM_SKIN, default the paper's 0.3 d).
//
// The estimate (printed with its parameters; docs/performance.md states
// the measured ones): a rank's step costs c_step times its owned particles
// (the decomposition's measured ns per particle-step on one rank), plus per
// step two reductions (alpha log2 P each), one message to each neighbour
// (alpha each) and its forward bytes at bandwidth beta; per contact-list
// build (every GP_COMM_BUILD_EVERY steps) one reduction (whether a particle
// goes beyond the neighbours: not under compaction) and two neighbour
// exchanges, the migration and the ghosts (counts, then records: 2 alpha
// per neighbour each), with the ghosts' records at beta; per backend call
// (every GP_COMM_STEPS_PER_CALL steps) today's distribute and gather of the
// whole system on every rank, c_call per particle of the whole system plus
// the gathered bytes (GP_COMM_CALL_BYTES per particle) at beta. Efficiency
// = c_step N / (P t_step(P)). The "no per-call gather" column drops the
// last term (the state kept distributed between calls, not built yet).
//
// Environment (defaults): GP_COMM_NS_STEP (measured ns per particle-step
// of one decomposed rank; required), GP_COMM_LATENCY_US (1.5),
// GP_COMM_GBYTES_S (10), GP_COMM_BUILD_EVERY (50), GP_COMM_STEPS_PER_CALL
// (10000, the paper campaign's thermo_every), GP_COMM_NS_CALL (1000 ns per
// particle), GP_COMM_CALL_BYTES (104 per particle: key, x, v, f, image).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/lammps_data.hpp"
#include "core/system/system.hpp"
#include "domain/traffic.hpp"

namespace {

std::vector<int> int_list(const std::string& text, const char* what) {
  std::vector<int> out;
  std::istringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    const int v = std::atoi(item.c_str());
    if (v < 1) {
      std::fprintf(stderr, "bench_comm: %s: '%s' is not a positive integer\n", what, item.c_str());
      std::exit(2);
    }
    out.push_back(v);
  }
  return out;
}

double env(const char* name, double fallback) {
  const char* v = std::getenv(name);
  if (!v) return fallback;
  char* end = nullptr;
  const double x = std::strtod(v, &end);
  if (end == v || *end || !(x > 0)) {
    std::fprintf(stderr, "bench_comm: %s='%s' is not a positive number\n", name, v);
    std::exit(2);
  }
  return x;
}

// The positions of `one` repeated r x r x r times in a box r times larger.
gp::System replicated_positions(const gp::System& one, int r) {
  gp::System s;
  s.box = one.box;
  s.box.lx *= r;
  s.box.ly *= r;
  s.box.lz *= r;
  s.box.xy *= r;
  s.box.xz *= r;
  s.box.yz *= r;
  s.particles.resize(one.size() * std::size_t(r) * r * r);
  std::size_t at = 0;
  for (int a = 0; a < r; ++a)
    for (int b = 0; b < r; ++b)
      for (int c = 0; c < r; ++c) {
        const gp::Vec3 shift = one.box.h_times({double(a), double(b), double(c)});
        for (const gp::Vec3& x : one.particles.x) s.particles.x[at++] = x + shift;
      }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 4) {
    std::fprintf(stderr, "usage: bench_comm DATA [replicas=1,2,5] [ranks=2,4,...,1024]\n");
    return 2;
  }
  if (!std::filesystem::exists(argv[1])) {
    std::fprintf(stderr, "bench_comm: no such file '%s'\n", argv[1]);
    return 2;
  }
  const std::vector<int> replicas = int_list(argc > 2 ? argv[2] : "1,2,5", "replicas");
  const std::vector<int> ranks = int_list(argc > 3 ? argv[3] : "2,4,8,16,32,64,128,256,512,1024", "ranks");
  if (!std::getenv("GP_COMM_NS_STEP")) {
    std::fprintf(stderr, "bench_comm: GP_COMM_NS_STEP (ns per particle-step of one decomposed rank) is required\n");
    return 2;
  }
  const double c_step = env("GP_COMM_NS_STEP", 1) * 1e-9, alpha = env("GP_COMM_LATENCY_US", 1.5) * 1e-6,
               beta = env("GP_COMM_GBYTES_S", 10) * 1e9, build_every = env("GP_COMM_BUILD_EVERY", 50),
               steps_per_call = env("GP_COMM_STEPS_PER_CALL", 10000), c_call = env("GP_COMM_NS_CALL", 1000) * 1e-9,
               call_bytes = env("GP_COMM_CALL_BYTES", 104);

  gp::System one = gp::read_lammps_data(argv[1]);
  one.contacts.skin = env("GP_COMM_SKIN", 0.3);
  const double r_comm = gp::communication_distance(one);
  std::printf("# bench_comm: %s, %zu particles, communication distance %.4g d (skin %.3g d)\n", argv[1], one.size(),
              r_comm, one.contacts.skin);
  std::printf(
      "# model: c_step %.4g ns/particle-step, alpha %.3g us, beta %.3g GB/s, a build every %g steps, "
      "a call every %g steps, c_call %.4g ns/particle, %g bytes/particle gathered\n",
      c_step * 1e9, alpha * 1e6, beta * 1e-9, build_every, steps_per_call, c_call * 1e9, call_bytes);
  std::printf("%10s %6s %10s %10s %9s %9s %6s %12s %10s %10s %10s\n", "particles", "ranks", "grid", "owned", "ghosts/o",
              "max g/o", "nbrs", "fwd B/step", "t_step us", "eff today", "eff distr");
  for (int r : replicas) {
    const gp::System s = r == 1 ? one : replicated_positions(one, r);
    const double n = double(s.size());
    for (int p : ranks) {
      gp::ProcessorGrid grid;
      try {
        grid = gp::choose_grid(s.box, r_comm, p);
      } catch (const std::runtime_error& e) {
        std::printf("%10zu %6d  %s\n", s.size(), p, e.what());
        continue;
      }
      const std::vector<gp::RankTraffic> t = gp::count_traffic(s, grid, r_comm);
      std::size_t owned_max = 0, ghosts = 0, nbrs = 0;
      std::uint64_t fwd_max = 0;
      double go_max = 0;
      for (const gp::RankTraffic& q : t) {
        owned_max = std::max(owned_max, q.owned);
        ghosts += q.ghosts;
        nbrs = std::max(nbrs, std::size_t(std::max(q.send_to, q.recv_from)));
        fwd_max = std::max(fwd_max, q.forward_bytes());
        go_max = std::max(go_max, q.owned ? double(q.ghosts) / double(q.owned) : 0.0);
      }
      std::size_t ghosts_max = 0;
      for (const gp::RankTraffic& q : t) ghosts_max = std::max(ghosts_max, q.ghosts);
      const double log2p = std::ceil(std::log2(double(p)));
      const double per_step = c_step * double(owned_max) + 2 * alpha * log2p + alpha * double(nbrs) + fwd_max / beta;
      const double per_build = alpha * log2p + 2 * (2 * alpha * double(nbrs)) +
                               double(ghosts_max) * double(gp::build_bytes_per_ghost) / beta;
      const double per_call = c_call * n + n * call_bytes / beta;
      const double distributed = per_step + per_build / build_every;
      const double today = distributed + per_call / steps_per_call;
      std::printf("%10zu %6d %10s %10.0f %9.3f %9.3f %6zu %12llu %10.1f %9.1f%% %9.1f%%\n", s.size(), p,
                  grid.text().c_str(), n / p, double(ghosts) / n, go_max, nbrs, (unsigned long long)fwd_max,
                  today * 1e6, 100 * c_step * n / (p * today), 100 * c_step * n / (p * distributed));
    }
  }
  return 0;
}
