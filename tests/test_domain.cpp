// The domain decomposition (domain/): the scenes of domain_scenes.hpp run
// under mpirun by tests/mpi/domain_probe.cpp on 1 to 8 ranks give the bits
// of one process (the CPU backend, in this process) for positions,
// velocities, forces, every bond entry's e_p and the tracked non-affine
// displacements; the processor grid's choice and refusals; and `grainpress
// md` under mpirun (its dump, a refused grid, an unstable run, a killed
// rank: Open MPI's mpirun ends the job, asserted here). Tallies (energies,
// virial, counts) and md's thermo rows are compared to the bit too: exact
// sums merged over the ranks (domain/decomposition.hpp).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

#include "campaign_fixture.hpp"
#include "core/io/lammps_data.hpp"
#include "core/system/system.hpp"
#include "domain/grid.hpp"
#include "domain_scenes.hpp"

using namespace gp_test;
using namespace gp::test;

TEST_CASE(
    "Domain decomposition gives one process's bits and tallies - compaction of a yielding solid on 1 2 3 4 and 8 ranks",
    "[mpi][domain]") {
  const std::int64_t steps = 300, stretch = 50;
  const OneProcess one = one_process("solid", steps, stretch);
  // the run yields bonds and rebuilds the contact list (it migrates)
  REQUIRE(one.s.bonds.count_activated() > 100);
  REQUIRE(one.s.contacts.builds > 2);
  std::string one_rank;
  for (int np : {1, 2, 3, 4, 8}) {
    INFO("np = " << np);
    const Probe p = run_probe(np, "solid", steps, stretch);
    // state, and energies, virial and counts of every stretch's last step
    require_one_process(p, one);
    if (np == 1) one_rank = p.bytes;
    // 8 ranks cut all three edges (the least surface in a cube)
    if (np == 8) CHECK(p.stats.find("grid 2 2 2\n") == 0);
    CHECK(first_difference(p.bytes, one_rank, one.s.size()) == "");
    // the same contact-list builds as one process
    CHECK(numbers_after(p.stats, "builds_total") == std::vector<double>{double(one.s.contacts.builds)});
  }
}

TEST_CASE(
    "Domain decomposition gives one process's bits and tallies - a sheared tilted box that flips on 1 2 3 4 and 8 "
    "ranks",
    "[mpi][domain]") {
  const std::int64_t steps = 300, stretch = 60;
  const gp::test::DomainScene start = gp::test::domain_scene("tilted");
  const OneProcess one = one_process("tilted", steps, stretch);
  // the tilt went past half an edge and flipped
  REQUIRE(start.system.box.xy > 0.4 * start.system.box.lx);
  REQUIRE(one.s.box.xy < 0.0);
  REQUIRE(one.s.bonds.count_activated() > 0);
  for (int np : {1, 2, 3, 4, 8}) {
    INFO("np = " << np);
    require_one_process(run_probe(np, "tilted", steps, stretch), one);
  }
}

TEST_CASE("Domain decomposition gives one process's bits - particles crossing several sub-boxes in one stretch",
          "[mpi][domain]") {
  const std::int64_t steps = 300;
  const gp::test::DomainScene start = gp::test::domain_scene("drifting");
  const OneProcess one = one_process("drifting", steps, steps);
  // on grid 4x1x1 a sub-box is 3 d along a: some particle moved across at
  // least two of them (unwrapped displacement along a beyond 6 d)
  double longest = 0.0;
  for (std::size_t i = 0; i < one.s.size(); ++i) {
    const gp::Vec3 u = one.s.box.unwrap(one.s.particles.x[i], one.s.particles.image[i]);
    longest = std::max(longest, u.x - start.system.particles.x[i].x);
  }
  REQUIRE(longest > 6.0);
  for (auto [np, grid] :
       {std::pair{4, std::string("4x1x1")}, std::pair{2, std::string("")}, std::pair{3, std::string("1x3x1")}}) {
    INFO("np = " << np << " grid " << grid);
    const Probe p = run_probe(np, "drifting", steps, steps, grid);
    require_one_process(p, one);
    // particles migrated within the one call
    double arrived = 0;
    for (double a : numbers_after(p.stats, "arrived")) arrived += a;
    CHECK(arrived > double(one.s.size()));
  }
}

TEST_CASE(
    "Domain decomposition gives one process's bits and tallies - bonds across a periodic face that is a sub-box face",
    "[mpi][domain]") {
  const std::int64_t steps = 100, stretch = 50;
  // grid 2x1x1: the periodic face at fractional a = 0 parts the two sub-boxes
  const gp::test::DomainScene start = gp::test::domain_scene("solid");
  const gp::System& s = start.system;
  int across = 0;
  for (const gp::BondPair& b : s.bonds.pairs()) {
    const double ai = s.box.to_fractional(s.particles.x[b.i]).x, aj = s.box.to_fractional(s.particles.x[b.j]).x;
    const bool periodic = std::fabs(ai - aj) > 0.5;   // the bond's minimum image crosses a = 0
    const bool two_ranks = (ai < 0.5) != (aj < 0.5);  // its ends on different sub-boxes
    across += periodic && two_ranks;
  }
  REQUIRE(across > 50);
  const OneProcess one = one_process("solid", steps, stretch);
  require_one_process(run_probe(2, "solid", steps, stretch, "2x1x1"), one);
}

TEST_CASE("Domain decomposition gives one process's bits and tallies - sub-boxes with no particles", "[mpi][domain]") {
  const std::int64_t steps = 200, stretch = 50;
  const OneProcess one = one_process("half_empty", steps, stretch);
  const Probe p = run_probe(4, "half_empty", steps, stretch, "4x1x1");
  require_one_process(p, one);
  // ranks 2 and 3 held nothing (owned 0 at some call)
  const std::vector<double> owned_min = numbers_after(p.stats, "owned_min");
  REQUIRE(owned_min.size() == 4);
  CHECK(owned_min[2] == 0);
  CHECK(owned_min[3] == 0);
}

TEST_CASE("Domain decomposition refuses a grid thinner than the communication distance before the run",
          "[mpi][domain]") {
  // 7 sub-boxes along a of 11.3 d: 1.6 d each, below the 1.8 d the scene needs
  const Probe p = run_probe(7, "solid", 10, 10, "7x1x1");
  CHECK(p.status != 0);
  CHECK(p.bytes.empty());
  CHECK_THAT(p.log,
             Catch::Contains("grid 7x1x1 is too fine for this scene") && Catch::Contains("at most 216 ranks fit"));
  // a grid of another size than the communicator
  const Probe q = run_probe(2, "solid", 10, 10, "2x2x1");
  CHECK(q.status != 0);
  CHECK_THAT(q.log, Catch::Contains("grid 2x2x1 has 4 sub-boxes for 2 ranks"));
}

TEST_CASE("Domain decomposition stops with the bond that outgrew the communication distance", "[mpi][domain]") {
  // one process runs it (its bond is 1 d + 2 skins long well before the end)
  const OneProcess one = one_process("tearing", 100, 100);
  REQUIRE(norm(one.s.particles.x[1] - one.s.particles.x[0]) > 3.0);
  const Probe p = run_probe(2, "tearing", 100, 100, "2x1x1");
  CHECK(p.status != 0);
  CHECK_THAT(p.log,
             Catch::Contains("the bond between particles 1 and 2 has outgrown the communication distance 1.6 d"));
}

TEST_CASE("The processor grid has the least surface among those that fit", "[domain]") {
  const gp::Box cube = gp::Box::cube(12.0);
  CHECK(gp::choose_grid(cube, 2.0, 8) == gp::ProcessorGrid{{2, 2, 2}});
  CHECK(gp::choose_grid(cube, 2.0, 1) == gp::ProcessorGrid{{1, 1, 1}});
  // a box long along a is cut along a
  gp::Box slab{{0, 0, 0}, 40.0, 10.0, 10.0};
  CHECK(gp::choose_grid(slab, 2.0, 4) == gp::ProcessorGrid{{4, 1, 1}});
  // 7 ranks in a cube of 12 d with 2 d to keep: 7x1x1 leaves 1.7 d, refused,
  // naming the most ranks that fit (6 per edge)
  CHECK_THROWS_WITH(gp::choose_grid(cube, 2.0, 7), Catch::Contains("at most 216 ranks fit"));
  CHECK(gp::largest_rank_count(cube, 2.0) == 216);
  CHECK(gp::grid_misfit(cube, 2.0, gp::ProcessorGrid{{6, 1, 1}}).empty());
  CHECK_THAT(gp::grid_misfit(cube, 2.0, gp::ProcessorGrid{{7, 1, 1}}), Catch::Contains("too fine"));
  // a tilted box's sub-boxes are measured normal to their faces
  gp::Box tilted = cube;
  tilted.xy = 6.0;
  CHECK_THAT(gp::grid_misfit(tilted, 2.0, gp::ProcessorGrid{{6, 1, 1}}), Catch::Contains("too fine"));
}

TEST_CASE("A processor grid is read from PxQxR", "[domain]") {
  CHECK(gp::parse_grid("2x3x1") == gp::ProcessorGrid{{2, 3, 1}});
  for (const char* bad : {"", "2x3", "2x3x", "0x1x1", "2x-1x1", "axbxc", "2x2x2x2", "2 x2x2"})
    CHECK_THROWS_WITH(gp::parse_grid(bad), Catch::Contains("expected PxQxR"));
}

TEST_CASE(
    "grainpress md under mpirun writes one process's dump on 2 and 3 ranks and refuses a grid too fine and stops an "
    "unstable run as one process does",
    "[mpi][domain][cli]") {
  const fs::path dir = scratch_dir("domain_md");
  const std::string data = (dir / "bulk.data").string();
  REQUIRE(grainpress("build bulk --side 8 --seed 3 --phi-points 0 --threads 1 --out " + data) == 0);
  const std::string md = std::string(GP_BINARY) + " md --data " + data +
                         " --steps 300 --thermo 100 --eps-p 0.01 --rate 1e-3 --threads 1 --dump ";
  const std::string mpirun = gp::test::mpirun + "-np ";
  REQUIRE(std::system((md + (dir / "one.dump").string() + " >" + (dir / "one.txt").string() + " 2>&1").c_str()) == 0);
  const std::string one = file_bytes(dir / "one.dump");
  REQUIRE(one.size() > 10000);
  for (int np : {2, 3}) {
    INFO("np = " << np);
    const fs::path dump = dir / ("np" + std::to_string(np) + ".dump"), log = dir / ("np" + std::to_string(np) + ".txt");
    const int rc =
        std::system((mpirun + std::to_string(np) + " " + md + dump.string() + " >" + log.string() + " 2>&1").c_str());
    INFO(file_bytes(log));
    REQUIRE(rc == 0);
    // the dump holds x, v, f to the bit (%.17g): one process's
    CHECK(file_bytes(dump) == one);
    // the table is printed once, by rank 0
    // (and its line naming the grid)
    const std::string out = file_bytes(log), serial_out = file_bytes(dir / "one.txt");
    CHECK(std::count(out.begin(), out.end(), '\n') == std::count(serial_out.begin(), serial_out.end(), '\n') + 1);
  }
  // 4 sub-boxes of 2 d along a: thinner than the 2.1 d the scene needs (bonds of up to 1.5 d plus two skins)
  const fs::path log = dir / "refused.txt";
  const int rc = std::system(
      (mpirun + "4 " + md + (dir / "refused.dump").string() + " --grid 4x1x1 >" + log.string() + " 2>&1").c_str());
  CHECK(rc != 0);
  CHECK_THAT(file_bytes(log),
             Catch::Contains("grid 4x1x1 is too fine for this scene") && Catch::Contains("ranks fit this scene"));
  CHECK(!fs::exists(dir / "refused.dump"));
  // a run that blows up (dt 0.5 tau, beyond the bonds' limit of about 0.18)
  // stops at one process's step with its diagnosis, printed once, exit 3
  const std::string unstable =
      std::string(GP_BINARY) + " md --data " + data + " --steps 300 --dt 0.5 --rate 1e-2 --threads 1";
  const fs::path u1 = dir / "unstable1.txt", u2 = dir / "unstable2.txt";
  const int rc1 = std::system((unstable + " >" + u1.string() + " 2>&1").c_str());
  const int rc2 = std::system((mpirun + "2 " + unstable + " >" + u2.string() + " 2>&1").c_str());
  REQUIRE(WIFEXITED(rc1));
  CHECK(WEXITSTATUS(rc1) == 3);
  CHECK(rc2 != 0);
  const std::string one_text = file_bytes(u1), two_text = file_bytes(u2);
  const std::size_t at = one_text.find("unstable at step");
  REQUIRE(at != std::string::npos);
  const std::string diagnosis = one_text.substr(at, one_text.find('\n', at) - at);
  CHECK_THAT(two_text, Catch::Contains(diagnosis));
  CHECK(two_text.find("unstable at step") == two_text.rfind("unstable at step"));
}

TEST_CASE(
    "grainpress md under mpirun prints one process's thermo table to the bit on 1 2 3 4 and 8 ranks - a yielding solid "
    "under compaction and a sheared tilted box",
    "[mpi][domain][cli]") {
  const fs::path dir = scratch_dir("domain_md_thermo");
  // the scenes' yielding solid (moving: it rebuilds its contact list and
  // migrates) and its sheared tilted box (xy = 0.45 lx, xz = 0.1 lx), as data files
  const std::string bulk = (dir / "bulk.data").string(), tilted = (dir / "tilted.data").string();
  gp::write_lammps_data(gp::test::yielding_solid(3), bulk);
  const gp::System sheared = gp::test::domain_scene("tilted").system;
  REQUIRE(!sheared.box.orthogonal());
  gp::write_lammps_data(sheared, tilted);
  for (const std::string& data : {bulk, tilted}) {
    INFO(data);
    // yields (eps_p 0.005) and rebuilds the contact list while compacted
    const std::string md = "md --data " + data + " --steps 300 --thermo 50 --eps-p 0.005 --rate 2e-3 --thermo-exact";
    const Output one = grainpress_on(dir, 0, md + " --threads 1");
    REQUIRE(one.rc == 0);
    const std::string table = one.out;
    INFO(table);
    REQUIRE(std::count(table.begin(), table.end(), '\n') == 8);  // header, step 0 and six rows
    // the last row has contacts and yielded bonds; the run rebuilt its list
    const std::vector<double> col = last_row(table);
    REQUIRE(col.size() == 16);
    CHECK(col[13] > 0);
    CHECK(col[14] > 0.01);
    CHECK(one.err.find(" 1 contact list builds") == std::string::npos);
    // one thread per rank (2,048 particles: below parallel_min_particles, threads would not engage)
    for (int np : {1, 2, 3, 4, 8}) {
      const int threads = 1;
      INFO("np = " << np);
      const Output p = grainpress_on(dir, np, md + " --threads " + std::to_string(threads));
      INFO(p.err);
      REQUIRE(p.rc == 0);
      CHECK(p.out == table);
    }
  }
}

namespace {

// The processes whose parent is `parent` (from /proc).
std::vector<pid_t> children_of(pid_t parent) {
  std::vector<pid_t> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(e.path() / "stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    // pid (comm) state ppid ...: comm may hold spaces, so read after the last ')'
    const std::size_t close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 1));
    std::string state;
    pid_t ppid = 0;
    rest >> state >> ppid;
    if (ppid == parent) out.push_back(pid_t(std::stol(name)));
  }
  return out;
}

}  // namespace

TEST_CASE("A killed rank of grainpress md under mpirun stops the other instead of leaving it waiting",
          "[mpi][domain][cli][faults]") {
  const fs::path dir = scratch_dir("domain_kill");
  const std::string data = (dir / "bulk.data").string();
  REQUIRE(grainpress("build bulk --side 8 --seed 3 --phi-points 0 --threads 1 --out " + data) == 0);
  const fs::path log = dir / "log";
  const pid_t mpirun = fork();
  if (mpirun == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    const std::string bin = GP_BINARY;
    execlp("mpirun", "mpirun", "--allow-run-as-root", "--oversubscribe", "-np", "2", bin.c_str(), "md", "--data",
           data.c_str(), "--steps", "100000000", "--thermo", "1000", "--threads", "1", static_cast<char*>(nullptr));
    _exit(127);
  }
  // wait for the table's first row (both ranks are stepping), then kill rank 1's process
  bool running = false;
  for (int k = 0; k < 600 && !running; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    running = file_bytes(log).find("\n         0 ") != std::string::npos;
  }
  std::vector<pid_t> ranks = children_of(mpirun);
  INFO(file_bytes(log));
  REQUIRE(running);
  REQUIRE(ranks.size() == 2);
  std::sort(ranks.begin(), ranks.end());
  REQUIRE(kill(ranks[1], SIGKILL) == 0);
  // mpirun and the other rank end within a minute (seconds in practice)
  int status = 0;
  bool ended = false;
  for (int k = 0; k < 600 && !ended; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ended = waitpid(mpirun, &status, WNOHANG) == mpirun;
  }
  if (!ended) {
    kill(mpirun, SIGKILL);
    waitpid(mpirun, &status, 0);
  }
  CHECK(ended);
  CHECK(!(WIFEXITED(status) && WEXITSTATUS(status) == 0));
  // the other rank is gone too (or a zombie awaiting its reaper), within seconds
  const auto alive = [](pid_t pid) {
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string line;
    if (!std::getline(stat, line)) return false;
    const std::size_t close = line.rfind(')');
    return close != std::string::npos && line.substr(close + 2, 1) != "Z";
  };
  bool gone = false;
  for (int k = 0; k < 200 && !gone; ++k) {
    gone = !alive(ranks[0]);
    if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  CHECK(gone);
  CHECK_THAT(file_bytes(log), Catch::Contains("exited on signal 9"));
}
