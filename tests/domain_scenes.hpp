#pragma once
// The scenes of the domain-decomposition tests (tests/test_domain*.cpp),
// built alike by the tests and by the program they run under mpirun
// (tests/mpi/domain_probe.cpp): small, deterministic for their seeds,
// sorted as jobs sort them, each with the integrator that runs it. Then,
// for the tests alone (grainpress_tests defines GP_DOMAIN_PROBE, the
// probe's path), running a scene in this process and under the probe,
// and comparing the two to the bit.
#include <algorithm>
#include <array>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/build/grain_packing.hpp"
#include "scenes.hpp"

#ifdef GP_DOMAIN_PROBE
#include <omp.h>

#include <catch2/catch.hpp>

#include "campaign_fixture.hpp"
#endif

namespace gp::test {

struct DomainScene {
  System system;
  Integrator integ;
};

// A scene's system readied as the compacted scenes are: the paper's
// effects with eps_p = 0.005 (bonds yield within a few hundred steps),
// sorted as jobs sort, random velocities of `amplitude` (random_velocities)
// from `seed`.
inline System yielding(System s, double amplitude, std::uint64_t seed) {
  s.model.eps_p = 0.005;
  s.sort_spatially();
  random_velocities(s, amplitude, seed);
  return s;
}

// A jiggled FCC solid of `cells`^3 cells (edge 1.41 d a cell), bonds
// within 1.2 d, from `seed`.
inline System fcc_solid(int cells, std::uint64_t seed) { return jiggled_fcc(cells, 1.0, 0.3, 1.2, seed); }

// `s` strained by the Voigt strain `e` (xx yy zz xy xz yz) and bonded
// afresh there, within 1.2 d.
inline System strained(System s, const std::array<double, 6>& e) {
  apply_strain(s, e.data());
  bond_all_within(s, 1.2);
  return s;
}

// The scene of `s` compacted at `rate` / tau and sheared at
// `shear_rate_xy` / tau (none by default), dt = 0.1 tau.
inline DomainScene compacted(System s, double rate, double shear_rate_xy = 0.0) {
  DomainScene d{std::move(s), {}};
  d.integ = compaction(d.system, rate);
  d.integ.deformation.shear_rate_xy = shear_rate_xy;
  return d;
}

// The scene of `s` run as it is (no deformation), dt = 0.1 tau.
inline DomainScene undeformed(System s) {
  DomainScene d{std::move(s), {}};
  d.integ.dt = 0.1;
  return d;
}

// A jiggled FCC solid of 8^3 cells (2,048 particles, edge 11.3 d), bonds
// within 1.2 d, the paper's effects with eps_p = 0.005, compacted at
// 2e-3 / tau, from random velocities of up to 0.15 d / tau per component
// (the contact list is rebuilt every few tens of steps): bonds yield
// within the first hundred steps.
inline System yielding_solid(std::uint64_t seed) { return yielding(fcc_solid(8, seed), 0.3, seed + 1); }

// A force tally as doubles, appended to `out`: energies, virial, the two
// counts (exact in a double below 2^53), the largest bond strain.
inline constexpr std::size_t tally_words = 12;
inline void put_tally(const ForceTally& t, std::vector<double>& out) {
  out.insert(out.end(), {t.e_bond, t.e_contact, t.e_wall});
  out.insert(out.end(), t.virial.v, t.virial.v + 6);
  out.insert(out.end(), {double(t.contact_entries), double(t.yield_entries), t.max_bond_strain});
}

inline DomainScene domain_scene(const std::string& name) {
  // compaction of a yielding bulk solid
  if (name == "solid") return compacted(yielding_solid(3), 2e-3);
  // the solid sheared to a tilted box (xy = 0.45 lx, xz = 0.1 lx), bonded
  // afresh there, sheared on at 4e-3 / tau (its tilt flips within 300
  // steps) and compacted
  if (name == "tilted")
    return compacted(yielding(strained(fcc_solid(8, 5), {0, 0, 0, 0.45, 0.1, 0}), 0.02, 6), 1e-3, 4e-3);
  if (name == "drifting") {
    // a bonded gas moving as a whole at (0.3, 0.2, 0.25) d / tau: in 300
    // steps each particle travels 9 x 6 x 7.5 d of the 12 d box, across
    // several sub-boxes; its non-affine displacements tracked
    System s = bonded_gas(700, 12.0, 11);
    for (Vec3& v : s.particles.v) v += Vec3{0.3, 0.2, 0.25};
    s.nonaffine.assign(s.size(), Vec3{});  // tracked: it migrates with its particle
    return undeformed(std::move(s));
  }
  if (name == "half_empty") {
    // the solid with the particles of fractional x >= 0.45 removed: with
    // four sub-boxes along a, the last two hold no particle
    System full = yielding_solid(7);
    System s;
    s.box = full.box;
    s.model = full.model;
    s.effects = full.effects;
    std::vector<std::int64_t> index(full.size(), -1);
    for (std::size_t i = 0; i < full.size(); ++i)
      if (full.box.to_fractional(full.particles.x[i]).x < 0.45) {
        index[i] = std::int64_t(s.size());
        s.particles.add(full.particles.id[i], full.particles.x[i]);
        s.particles.v.back() = full.particles.v[i];
      }
    std::vector<BondPair> pairs;
    for (const BondPair& b : full.bonds.pairs())
      if (index[b.i] >= 0 && index[b.j] >= 0)
        pairs.push_back({std::uint32_t(index[b.i]), std::uint32_t(index[b.j]), b.r0});
    s.bonds = Bonds::from_pairs(s.size(), pairs);
    return compacted(std::move(s), 2e-3);
  }
  if (name == "tearing") {
    // one bond across the middle of a 12 d box, its ends flying apart at
    // 1 d / tau, undamped, yielding at once (eps_p = 1e-3): it outgrows the
    // communication distance (1 d + two skins) within a few tens of steps
    System s;
    s.box = Box::cube(12.0);
    s.particles.add(1, {5.5, 6.0, 6.0});
    s.particles.add(2, {6.5, 6.0, 6.0});
    s.particles.v[0] = {-0.5, 0, 0};
    s.particles.v[1] = {0.5, 0, 0};
    s.bonds = Bonds::from_pairs(2, {BondPair{0, 1, 1.0}});
    s.effects = Effects::paper();
    s.model.eps_p = 1e-3;
    s.model.gamma = 0.0;
    return undeformed(std::move(s));
  }
  // 8 grains of R = 3 d (the quick start's scene, 1,130 particles, box
  // 12.6 d), eps_p = 0.005, small random velocities, compacted at
  // 5e-3 / tau: the grains meet within the first few hundred steps
  if (name == "packing") return compacted(yielding(grain_packing(8, 3.0, 1), 0.05, 2), 5e-3);
  // a solid of 6^3 cells (864 particles) stretched 8 % along a and bonded
  // afresh (box 9.2 x 8.5 x 8.5 d), sheared at xy 1.5e-2 / tau and
  // compacted at 2e-3 / tau: the width normal to a shrinks below the
  // others (by 10 % at tilt 0.5 ly), so the least-surface grid of 2 ranks
  // changes from 2x1x1 while it runs
  if (name == "sheared_long")
    return compacted(yielding(strained(fcc_solid(6, 13), {0.08, 0, 0, 0, 0, 0}), 0.05, 14), 2e-3, 1.5e-2);
  // a solid of 4^3 cells (256 particles, edge 5.66 d): three sub-boxes
  // along a are 1.89 d thick, just above its communication distance
  // (bonds of up to 1.2 d plus two skins); compacted at 1e-2 / tau, they
  // become thinner than it within a few hundred steps
  if (name == "thinning") return compacted(yielding(fcc_solid(4, 17), 0.05, 18), 1e-2);
  // the yielding solid at 13^3 cells (8,788 particles): above
  // parallel_min_particles (core/state/parallel.hpp) on each of 2 ranks,
  // so each rank's kernels run on its threads
  if (name == "threads") return compacted(yielding(fcc_solid(13, 19), 0.3, 20), 2e-3);
  throw std::invalid_argument("no domain scene '" + name + "'");
}

#ifdef GP_DOMAIN_PROBE

// How the tests start mpirun: as root, Open MPI needs to be told;
// --oversubscribe: more ranks than the machine's cores; no leak checks of
// Open MPI's own allocations. Followed by further options, then -np N.
inline const std::string mpirun =
    "ASAN_OPTIONS=detect_leaks=0 mpirun --allow-run-as-root --oversubscribe -x ASAN_OPTIONS ";

inline std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline std::string as_bytes(const std::vector<double>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
}

// x, v, f, then e_p, then the tracked non-affine displacements: the probe's layout
inline std::string state_bytes(const System& s) {
  std::string b;
  const auto put = [&](const void* p, std::size_t n) { b.append(static_cast<const char*>(p), n); };
  put(s.particles.x.data(), s.size() * sizeof(Vec3));
  put(s.particles.v.data(), s.size() * sizeof(Vec3));
  put(s.particles.f.data(), s.size() * sizeof(Vec3));
  put(s.bonds.e_p.data(), s.bonds.e_p.size() * sizeof(double));
  put(s.nonaffine.data(), s.nonaffine.size() * sizeof(Vec3));
  return b;
}

// "" when the states a and b of n particles are the same bits, else where
// they first differ (which array, which particle or entry)
inline std::string first_difference(const std::string& a, const std::string& b, std::size_t n) {
  if (a.size() != b.size()) return "sizes " + std::to_string(a.size()) + " and " + std::to_string(b.size());
  const std::size_t at = std::size_t(std::mismatch(a.begin(), a.end(), b.begin()).first - a.begin());
  if (at == a.size()) return "";
  const std::size_t vec = at / sizeof(Vec3);
  const char* what[3] = {"x", "v", "f"};
  if (vec < 3 * n) return std::string(what[vec / n]) + " of particle " + std::to_string(vec % n);
  return "e_p of bond entry or non-affine displacement at byte " + std::to_string(at - 3 * n * sizeof(Vec3));
}

// "" when the tallies are the same bits, else the first field that differs
inline std::string tally_difference(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return "tally sizes " + std::to_string(a.size()) + " and " + std::to_string(b.size());
  const std::size_t at = std::size_t(std::mismatch(a.begin(), a.end(), b.begin()).first - a.begin());
  if (at == a.size()) return "";
  const char* field[tally_words] = {"e_bond",    "e_contact",       "e_wall",        "virial xx",
                                    "virial yy", "virial zz",       "virial xy",     "virial xz",
                                    "virial yz", "contact_entries", "yield_entries", "max_bond_strain"};
  const std::size_t w = at / sizeof(double);
  return std::string(field[w % tally_words]) + " of stretch " + std::to_string(w / tally_words);
}

struct OneProcess {
  System s;
  std::string bytes, tally;     // the state in the probe's layout; each stretch's last tally, as the probe writes it
  std::vector<double> tallies;  // the same tallies as doubles
};

// The scene run in this process by the CPU backend on one thread, in
// stretches as the probe runs it.
inline OneProcess one_process(const std::string& scene, std::int64_t steps, std::int64_t stretch) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  DomainScene d = domain_scene(scene);
  d.integ.setup(d.system);
  std::vector<double> tallies;
  for (std::int64_t k = 0; k < steps; k += stretch)
    put_tally(d.integ.run(d.system, std::min(stretch, steps - k)), tallies);
  omp_set_num_threads(threads);
  std::string bytes = state_bytes(d.system);
  std::string tally = as_bytes(tallies);
  return {std::move(d.system), std::move(bytes), std::move(tally), std::move(tallies)};
}

// What the probe left: its exit status, state, tallies, counts, output.
struct Probe {
  int status = -1;
  std::string bytes, tally, stats, log;
};

// The scene run by the probe under mpirun on np ranks of `threads`
// threads each, on `grid` (PxQxR; "": the chosen one).
inline Probe run_probe(int np, const std::string& scene, std::int64_t steps, std::int64_t stretch,
                       const std::string& grid = "", int threads = 1) {
  const std::filesystem::path dir =
      gp_test::scratch_dir("domain_" + scene + "_" + std::to_string(np) + "_" + std::to_string(threads) + "_" +
                           std::to_string(steps) + "_" + grid);
  const std::filesystem::path out = dir / "state.bin";
  const std::string cmd = "OMP_NUM_THREADS=" + std::to_string(threads) + " " + mpirun + "-x OMP_NUM_THREADS -np " +
                          std::to_string(np) + " " + GP_DOMAIN_PROBE + " " + scene + " " + std::to_string(steps) + " " +
                          std::to_string(stretch) + " " + out.string() + " " + grid + " >" + (dir / "log").string() +
                          " 2>&1";
  Probe p;
  p.status = std::system(cmd.c_str());
  p.bytes = file_bytes(out);
  p.tally = file_bytes(out.string() + ".tally");
  p.stats = file_bytes(out.string() + ".stats");
  p.log = file_bytes(dir / "log");
  return p;
}

// The probe ran to its end and left one process's state (x, v, f, e_p,
// non-affine displacements) and every stretch's tally, to the bit.
inline void require_one_process(const Probe& p, const OneProcess& one) {
  INFO(p.log);
  REQUIRE(p.status == 0);
  CHECK(first_difference(p.bytes, one.bytes, one.s.size()) == "");
  CHECK(tally_difference(p.tally, one.tally) == "");
}

// What a grainpress command left: its exit status, standard output and error.
struct Output {
  int rc = -1;
  std::string out, err;
};

// grainpress `args` on np ranks under mpirun (np 0: one plain process, no
// mpirun), its output kept in dir/np<N>.out and .err.
inline Output grainpress_on(const std::filesystem::path& dir, int np, const std::string& args) {
  const std::filesystem::path out = dir / ("np" + std::to_string(np) + ".out"),
                              err = dir / ("np" + std::to_string(np) + ".err");
  const std::string launch = np == 0 ? std::string() : mpirun + "-np " + std::to_string(np) + " ";
  Output o;
  o.rc = std::system((launch + GP_BINARY + " " + args + " >" + out.string() + " 2>" + err.string()).c_str());
  o.out = file_bytes(out);
  o.err = file_bytes(err);
  return o;
}

// The number after `word` in the probe's counts, for every line that has it.
inline std::vector<double> numbers_after(const std::string& stats, const std::string& word) {
  std::vector<double> out;
  std::istringstream in(stats);
  for (std::string line; std::getline(in, line);) {
    std::istringstream l(line);
    for (std::string w; l >> w;)
      if (w == word) {
        double x;
        l >> x;
        out.push_back(x);
      }
  }
  return out;
}

// The numbers of a table's last line (md's thermo rows).
inline std::vector<double> last_row(const std::string& table) {
  std::istringstream last(table.substr(table.rfind('\n', table.size() - 2) + 1));
  return {std::istream_iterator<double>(last), std::istream_iterator<double>()};
}
#endif

}  // namespace gp::test
