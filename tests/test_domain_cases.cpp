// The domain decomposition's harder cases (domain/decomposition.hpp), each
// a scene of tests/domain_scenes.hpp run under mpirun by
// tests/mpi/domain_probe.cpp against one process (the CPU backend, here,
// on one thread): a packing of grains under compaction on 1 to 4 ranks; a
// sheared and compacted box whose automatic grid changes between calls; a
// compaction that makes the sub-boxes thinner than the communication
// distance (the clear stop, chosen or given grid); two threads on each of
// two ranks. Compared to the bit: x, v, f, every bond entry's e_p and the
// tally of each stretch's last step.
#include <catch2/catch.hpp>

#include <omp.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#include "campaign_fixture.hpp"
#include "core/state/parallel.hpp"
#include "domain_scenes.hpp"

using namespace gp_test;
using namespace gp::test;

namespace {

std::string grid_line(const std::string& stats) { return stats.substr(0, stats.find('\n')); }

}  // namespace

TEST_CASE(
    "Domain decomposition gives one process's bits and tallies - compaction of a packing of grains on 1 2 3 and 4 "
    "ranks",
    "[mpi][domain]") {
  const std::int64_t steps = 400, stretch = 100;
  const OneProcess one = one_process("packing", steps, stretch);
  // the grains met: the last stretch's tally counts contacts, and more
  // than the first's; the contact list was rebuilt (particles migrate)
  const std::size_t last = one.tallies.size() - gp::test::tally_words;
  REQUIRE(one.tallies[last + 9] > 100);
  REQUIRE(one.tallies[last + 9] > one.tallies[9]);
  REQUIRE(one.s.contacts.builds > 2);
  for (int np : {1, 2, 3, 4}) {
    INFO("np = " << np);
    require_one_process(run_probe(np, "packing", steps, stretch), one);
  }
}

TEST_CASE(
    "Domain decomposition gives one process's bits while the chosen grid changes between calls - a box sheared and "
    "compacted on 2 ranks",
    "[mpi][domain]") {
  const std::int64_t steps = 400, stretch = 50;
  const OneProcess one = one_process("sheared_long", steps, stretch);
  // the first call's grid cuts a (the longest width), the last call's
  // does not (the shear made a's width the least)
  const Probe first = run_probe(2, "sheared_long", stretch, stretch);
  INFO(first.log);
  REQUIRE(first.status == 0);
  CHECK(grid_line(first.stats) == "grid 2 1 1");
  const Probe r = run_probe(2, "sheared_long", steps, stretch);
  require_one_process(r, one);
  CHECK(grid_line(r.stats).rfind("grid 1 ", 0) == 0);
}

TEST_CASE(
    "Domain decomposition gives one process's bits while the chosen grid changes within one call - a box sheared and "
    "compacted on 2 ranks",
    "[mpi][domain]") {
  // the whole run in one call: the grid is chosen afresh between two steps
  const std::int64_t steps = 400;
  const OneProcess one = one_process("sheared_long", steps, steps);
  const Probe r = run_probe(2, "sheared_long", steps, steps);
  require_one_process(r, one);
  CHECK(grid_line(r.stats).rfind("grid 1 ", 0) == 0);
  // the counts of the call's first grid are kept: every build counted
  const std::vector<double> builds = numbers_after(r.stats, "builds");
  REQUIRE(builds.size() == 2);
  CHECK(builds[0] == double(one.s.contacts.builds) - 1);
}

TEST_CASE(
    "Domain decomposition stops a compaction whose sub-boxes become thinner than the communication distance - a chosen "
    "grid and a given one alike",
    "[mpi][domain]") {
  // one process runs the whole compaction
  const std::int64_t steps = 400, stretch = 50;
  const OneProcess one = one_process("thinning", steps, stretch);
  REQUIRE(one.s.box.lx < 5.0);
  // 3 ranks: at the start 3 sub-boxes along one edge fit (the first
  // stretch runs as one process does), at step 84 no grid of 3 does
  const Probe start = run_probe(3, "thinning", stretch, stretch);
  INFO(start.log);
  REQUIRE(start.status == 0);
  CHECK(first_difference(start.bytes, one_process("thinning", stretch, stretch).bytes, one.s.size()) == "");
  for (const std::string grid : {"", "3x1x1"}) {
    INFO("grid '" << grid << "'");
    const Probe r = run_probe(3, "thinning", steps, stretch, grid);
    INFO(r.log);
    CHECK(r.status != 0);
    CHECK(r.bytes.empty());
    CHECK_THAT(r.log, Catch::Contains("domain decomposition at step 84: grid ") &&
                          Catch::Contains(" is too fine for this scene: its sub-boxes are 1.7337 d thick") &&
                          Catch::Contains("thinner than the communication distance 1.75989 d"));
    if (!grid.empty()) CHECK_THAT(r.log, Catch::Contains("grid 3x1x1 is too fine"));
  }
}

TEST_CASE(
    "Domain decomposition gives one process's bits with two threads on each of two ranks - a solid above "
    "parallel_min_particles per rank",
    "[mpi][domain]") {
  const std::int64_t steps = 300, stretch = 100;
  const OneProcess one = one_process("threads", steps, stretch);
  REQUIRE(one.s.bonds.count_activated() > 100);
  const Probe r = run_probe(2, "threads", steps, stretch, "", 2);
  require_one_process(r, one);
  // each rank held enough particles for its kernels to run on threads
  const std::vector<double> owned_min = numbers_after(r.stats, "owned_min");
  REQUIRE(owned_min.size() == 2);
  for (double n : owned_min) CHECK(n >= double(gp::parallel_min_particles));
}

TEST_CASE(
    "grainpress md under mpirun gives one process's thermo table and dump to the bit on 2 3 and 4 ranks - compaction "
    "of a packing of grains",
    "[mpi][domain][cli]") {
  const fs::path dir = scratch_dir("domain_cases_md_packing");
  const std::string data = (dir / "packing.data").string();
  REQUIRE(grainpress("build packing --grains 8 --radius 3 --seed 1 --phi-points 0 --threads 1 --out " + data) == 0);
  // compacted at 5e-3 / tau for 400 steps: the grains meet and bonds yield
  const std::string md =
      "md --data " + data + " --steps 400 --thermo 100 --eps-p 0.005 --rate 5e-3 --thermo-exact --threads 1 --dump ";
  const Output one = grainpress_on(dir, 0, md + (dir / "one.dump").string());
  REQUIRE(one.rc == 0);
  const std::string table = one.out, dump = file_bytes(dir / "one.dump");
  INFO(table);
  REQUIRE(std::count(table.begin(), table.end(), '\n') == 6);  // header, step 0 and four rows
  // the last row counts contacts (column 14 of 16)
  const std::vector<double> col = last_row(table);
  REQUIRE(col.size() == 16);
  CHECK(col[13] > 0);
  REQUIRE(dump.size() > 10000);
  for (int np : {2, 3, 4}) {
    INFO("np = " << np);
    const fs::path d = dir / ("np" + std::to_string(np) + ".dump");
    const Output p = grainpress_on(dir, np, md + d.string());
    INFO(p.err);
    REQUIRE(p.rc == 0);
    CHECK(p.out == table);
    CHECK(file_bytes(d) == dump);
  }
}
