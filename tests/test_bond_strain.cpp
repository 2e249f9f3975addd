// Bond-strain statistics of e = (r - r0)/r0: exact on a hand-built
// configuration, histogram counts add up to the number of bonds, the
// moments agree with a brute-force pass over Bonds::pairs(), the plastic
// fraction is 0 in an elastic run and a direct count otherwise, and the
// thread count changes nothing.
#include <catch2/catch.hpp>

#include <omp.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "core/integrate/deformation.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/io/lammps_data.hpp"
#include "core/measure/bond_strain.hpp"
#include "core/system/system.hpp"
#include "scenes.hpp"

using namespace gp;

namespace {

using gp::test::jiggled_fcc;

// Compresses isotropically at a per-edge true strain rate for `steps` steps.
void compress(System& s, double rate, std::int64_t steps) {
  Integrator integ;
  integ.dt = 0.1;
  integ.deformation.reference = s.box;
  integ.deformation.t_reference = s.time;
  integ.deformation.compaction = StrainSchedule::constant(rate);
  integ.run(s, steps);
}

void require_consistent(const BondStrainStats& st, std::uint64_t bonds) {
  REQUIRE(st.bonds == bonds);
  REQUIRE(st.compression.total() == st.compression_bonds);
  REQUIRE(st.tension.total() == st.tension_bonds);
  REQUIRE(st.compression.total() + st.tension.total() == bonds);
  REQUIRE(st.linear.total() == bonds);
}

}  // namespace

TEST_CASE("Bond-strain statistics of a hand-built configuration equal the known strains", "[strain]") {
  // Pairs of particles far apart in a big box, each bond with r0 = 1 and a
  // length 1 + e with e a power of two, so e = (r - r0)/r0 is exact.
  const double strains[] = {-0.5, -0.25, -0x1p-10, -0x1p-21, 0.0, 0x1p-5, 0x1p-10, 0x1p-12, 0.5, 1.5};
  System s;
  s.box = Box::cube(100.0);
  std::vector<BondPair> pairs;
  std::uint32_t k = 0;
  for (double e : strains) {
    const Vec3 at{5.0 + 8.0 * k, 50, 50};
    s.particles.add(2 * k + 1, at);
    s.particles.add(2 * k + 2, at + Vec3{1.0 + e, 0, 0});
    pairs.push_back({2 * k, 2 * k + 1, 1.0});
    ++k;
  }
  s.bonds = Bonds::from_pairs(s.size(), pairs);
  s.bonds.activated[s.bonds.row_begin(0)] = 1;  // mark one bond (both copies) plastic
  s.bonds.activated[s.bonds.row_begin(1)] = 1;

  StrainHistogramOptions o;
  o.log_min = 1e-6;
  o.log_max = 1.0;
  o.log_bins = 6;  // one bin per decade
  o.linear_min = -0.4;
  o.linear_max = 0.4;
  o.linear_bins = 4;  // width 0.2
  const BondStrainStats st = bond_strain_stats(s, o);
  require_consistent(st, 10);
  REQUIRE(st.compression_bonds == 4);
  REQUIRE(st.tension_bonds == 6);
  REQUIRE(st.plastic_bonds == 1);
  REQUIRE(st.frac_plastic == 0.1);
  // bin k is [1e-6 10^k, 1e-6 10^(k+1)): compression |e| = 0.5 (5), 0.25 (5), 2^-10 = 9.8e-4 (2),
  // 2^-21 = 4.8e-7 (under)
  CHECK(st.compression.underflow == 1);
  CHECK(st.compression.counts == std::vector<std::uint64_t>{0, 0, 1, 0, 0, 2});
  CHECK(st.compression.overflow == 0);
  // tension 0 (under), 2^-5 = 0.031 (4), 2^-10 (2), 2^-12 = 2.4e-4 (2), 0.5 (5), 1.5 (over)
  CHECK(st.tension.underflow == 1);
  CHECK(st.tension.counts == std::vector<std::uint64_t>{0, 0, 2, 0, 1, 1});
  CHECK(st.tension.overflow == 1);
  // linear bins [-0.4,-0.2) [-0.2,0) [0,0.2) [0.2,0.4): -0.5 under, -0.25, two small negatives,
  // 0 and three small positives, 0.5 and 1.5 over
  CHECK(st.linear.underflow == 1);
  CHECK(st.linear.counts == std::vector<std::uint64_t>{1, 2, 4, 0});
  CHECK(st.linear.overflow == 2);
  // moments: every term is a dyadic number, so the sums are exact and only the
  // final division and square root round (relative 1 ulp)
  double sum = 0, sum_abs = 0, sum2 = 0;
  for (double e : strains) {
    sum += e;
    sum_abs += std::abs(e);
    sum2 += e * e;
  }
  CHECK(st.mean == sum / 10);
  CHECK(st.mean_abs == sum_abs / 10);
  CHECK(st.rms == std::sqrt(sum2 / 10));
  CHECK(st.max == 1.5);
}

TEST_CASE("Bond-strain histogram counts add up to the number of bonds and the moments match a direct pass",
          "[strain]") {
  System s = jiggled_fcc(4, 1.0, 0.1, 1.5, 7);
  compress(s, 1e-3, 100);  // per-edge strain 1e-2
  // linear bins narrowly about the mean, so both under- and overflow are used
  const double m = bond_strain_stats(s).mean;
  StrainHistogramOptions o;
  o.linear_min = m - 0.1 * std::abs(m);
  o.linear_max = m + 0.1 * std::abs(m);
  const BondStrainStats st = bond_strain_stats(s, o);
  require_consistent(st, s.bonds.count());
  CHECK(st.linear.underflow > 0);
  CHECK(st.linear.overflow > 0);
  CHECK(st.compression_bonds > st.tension_bonds);  // compressed: more bonds in compression (paper Sec. 3.3)
  // brute force over each bond once
  double sum = 0, sum_abs = 0, sum2 = 0, mx = 0;
  std::vector<std::uint64_t> comp(o.log_bins + 2, 0);
  for (const BondPair& p : s.bonds.pairs()) {
    const double e = (norm(s.box.minimum_image(s.particles.x[p.j] - s.particles.x[p.i])) - p.r0) / p.r0;
    sum += e;
    sum_abs += std::abs(e);
    sum2 += e * e;
    mx = std::max(mx, std::abs(e));
    if (e < 0) ++comp[std::size_t(st.compression.bin_of(-e) + 1)];
  }
  const double nb = double(s.bonds.count());
  // tolerance: round-off of sums of ~10^4 terms of either sign, relative 1e-12
  CHECK(st.mean == Approx(sum / nb).epsilon(1e-12));
  CHECK(st.mean_abs == Approx(sum_abs / nb).epsilon(1e-12));
  CHECK(st.rms == Approx(std::sqrt(sum2 / nb)).epsilon(1e-12));
  CHECK(st.max == mx);
  CHECK(comp.front() == st.compression.underflow);
  CHECK(comp.back() == st.compression.overflow);
  for (std::size_t b = 0; b < st.compression.bins(); ++b) CHECK(comp[b + 1] == st.compression.counts[b]);
  // log bins: every bin value lies in [edge_k, edge_k+1)
  for (std::size_t b = 0; b < st.compression.bins(); ++b) CHECK(st.compression.edges[b] < st.compression.edges[b + 1]);
  CHECK(st.compression.edges.front() == 1e-6);
  CHECK(st.compression.edges.back() == 1.0);
}

TEST_CASE("No bond is plastically activated in an elastic run (eps_p = 1)", "[strain]") {
  System s = jiggled_fcc(3, 1.0, 0.1, 1.5, 11);
  s.model.eps_p = 1.0;
  compress(s, 1e-3, 100);
  const BondStrainStats st = bond_strain_stats(s);
  require_consistent(st, s.bonds.count());
  CHECK(st.max > 1e-3);  // the bonds did strain
  CHECK(st.plastic_bonds == 0);
  CHECK(st.frac_plastic == 0.0);
}

TEST_CASE("The plastic fraction is the fraction of bonds whose plastic strain moved", "[strain]") {
  System s = jiggled_fcc(3, 1.0, 0.1, 1.5, 13);
  s.model.eps_p = 6e-3;
  compress(s, 1e-3, 100);  // per-edge strain 1e-2: past eps_p for many bonds, not all
  const BondStrainStats st = bond_strain_stats(s);
  require_consistent(st, s.bonds.count());
  std::uint64_t direct = 0;
  for (const BondPair& p : s.bonds.pairs()) direct += p.e_p != 0.0;
  CHECK(direct > 0);
  CHECK(direct < s.bonds.count());
  CHECK(st.plastic_bonds == direct);
  CHECK(st.frac_plastic == double(direct) / double(s.bonds.count()));
}

TEST_CASE("The thread count does not change the bond-strain statistics", "[strain]") {
  // 6^3 x 4 = 864 particles: two blocks of the deterministic reduction
  System s = jiggled_fcc(6, 1.0, 0.1, 1.5, 17);
  compress(s, 1e-3, 20);
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const BondStrainStats a = bond_strain_stats(s);
  omp_set_num_threads(2);
  const BondStrainStats b = bond_strain_stats(s);
  omp_set_num_threads(3);
  const BondStrainStats c = bond_strain_stats(s);
  omp_set_num_threads(before);
  for (const BondStrainStats* x : {&b, &c}) {
    CHECK(x->mean == a.mean);
    CHECK(x->mean_abs == a.mean_abs);
    CHECK(x->rms == a.rms);
    CHECK(x->max == a.max);
    CHECK(x->compression.counts == a.compression.counts);
    CHECK(x->tension.counts == a.tension.counts);
    CHECK(x->linear.counts == a.linear.counts);
    CHECK(x->linear.underflow == a.linear.underflow);
    CHECK(x->linear.overflow == a.linear.overflow);
  }
}

TEST_CASE("Bad histogram ranges are refused with a message", "[strain]") {
  System s;
  StrainHistogramOptions o;
  o.log_min = 0.0;
  CHECK_THROWS_WITH(bond_strain_stats(s, o), Catch::Contains("0 < min < max"));
  o = {};
  o.linear_min = 0.1;
  o.linear_max = -0.1;
  CHECK_THROWS_WITH(bond_strain_stats(s, o), Catch::Contains("min < max"));
}

namespace {
// Runs a shell command, returns its stdout and sets the exit status.
std::string run(const std::string& cmd, int& status) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  while (p && std::fgets(buf, sizeof buf, p)) out += buf;
  status = p ? pclose(p) : -1;
  return out;
}
}  // namespace

TEST_CASE("grainpress measure strains reports the strains against the built lengths of a reference file", "[strain]") {
  // a perfect FCC lattice compressed uniformly by 1% per edge: every bond has
  // e = -0.01 (to round-off), against the lattice as built
  System s = jiggled_fcc(3, 1.0, 0.0, 1.2, 1);
  // per-process names: several builds may run the tests at once
  const std::string tag = std::to_string(::getpid());
  const std::string ref = "/tmp/gp_strains_ref_" + tag + ".data", cur = "/tmp/gp_strains_cur_" + tag + ".data";
  write_lammps_data(s, ref);
  const double e[6] = {-0.01, -0.01, -0.01, 0, 0, 0};
  apply_strain(s, e);
  write_lammps_data(s, cur);
  int status = 0;
  const std::string out =
      run(std::string(GP_BINARY) + " measure strains --json --data " + cur + " --reference " + ref, status);
  REQUIRE(status == 0);
  CHECK(out.find("\"bonds\": 648,") != std::string::npos);  // 6 per particle, 108 particles
  CHECK(out.find("\"compression_bonds\": 648,") != std::string::npos);
  const auto at = out.find("\"max\": ");
  REQUIRE(at != std::string::npos);
  CHECK(std::stod(out.substr(at + 7)) == Approx(0.01).epsilon(1e-12));  // round-off of 17-digit files
  // a missing reference: non-zero exit, the message names the file
  const std::string err =
      run(std::string(GP_BINARY) + " measure strains --data " + cur + " --reference /tmp/gp_no_such_file.data 2>&1",
          status);
  CHECK(status != 0);
  CHECK(err.find("gp_no_such_file.data") != std::string::npos);
  std::remove(ref.c_str());
  std::remove(cur.c_str());
}
