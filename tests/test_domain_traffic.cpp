// The communication of a decomposition counted without running it
// (domain/traffic.hpp) is what the decomposition does: the owned particles,
// ghosts and forward bytes of every rank equal the counts a run under
// mpirun reports (tests/mpi/domain_probe.cpp), and the counts balance.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "campaign_fixture.hpp"
#include "domain/traffic.hpp"
#include "domain_scenes.hpp"

namespace {

// The yielding solid of domain_scenes.hpp as a run starts it: its forces
// and contact list set up, so the communication distance is the run's.
gp::System solid_set_up() {
  gp::test::DomainScene d = gp::test::domain_scene("solid");
  d.integ.setup(d.system);
  return std::move(d.system);
}

struct RankCounts {
  double owned = -1, ghosts = -1, arrived = -1, builds = -1, forward_bytes = -1, far_migrations = -1;
};

// A scene of domain_scenes.hpp run for `steps` in one stretch under mpirun
// on `grid`; each rank's counts as the probe writes them (one line a rank,
// in rank order).
std::vector<RankCounts> probe_counts(const gp::ProcessorGrid& grid, const std::string& scene, int steps) {
  const gp::test::Probe p = gp::test::run_probe(grid.ranks(), scene, steps, steps, grid.text());
  INFO(p.log);
  REQUIRE(p.status == 0);
  const auto field = [&](const char* word) {
    std::vector<double> v = gp::test::numbers_after(p.stats, word);
    REQUIRE(v.size() == std::size_t(grid.ranks()));
    return v;
  };
  const std::vector<double> owned = field("owned"), ghosts = field("ghosts_max"), arrived = field("arrived"),
                            builds = field("builds"), fwd = field("forward_bytes"), far = field("far_migrations");
  std::vector<RankCounts> ranks(std::size_t(grid.ranks()));
  for (std::size_t r = 0; r < ranks.size(); ++r)
    ranks[r] = {owned[r], ghosts[r], arrived[r], builds[r], fwd[r], far[r]};
  return ranks;
}

}  // namespace

namespace {

// The ghosts of each rank by brute force, from a second statement of the
// rule: a particle of another rank is a ghost of rank r when, along every
// cut dimension, its fractional distance to r's sub-box (periodic) times
// the box's width there is within the communication distance.
std::vector<std::size_t> ghosts_by_distance(const gp::System& s, const gp::ProcessorGrid& grid, double r_comm) {
  const auto w = s.box.perpendicular_widths();
  const gp::SubBoxes sub(s.box, grid, r_comm);
  std::vector<std::size_t> ghosts(std::size_t(grid.ranks()), 0);
  for (int r = 0; r < grid.ranks(); ++r) {
    const int c[3] = {r % grid.n[0], (r / grid.n[0]) % grid.n[1], r / (grid.n[0] * grid.n[1])};
    for (const gp::Vec3& x : s.particles.x) {
      if (sub.owner(x) == r) continue;
      const gp::Vec3 f = s.box.to_fractional(x);
      bool near = true;
      for (int k = 0; k < 3 && near; ++k) {
        const int n = grid.n[k];
        if (n == 1) continue;
        const double u = f[k] - std::floor(f[k]), lo = double(c[k]) / n, hi = double(c[k] + 1) / n;
        double d = 0.0;  // to [lo, hi) on the unit circle
        if (u < lo || u >= hi)
          d = std::min({std::fabs(u - lo), std::fabs(u - hi), 1.0 - std::fabs(u - lo), 1.0 - std::fabs(u - hi)});
        near = d * w[k] <= r_comm;
      }
      ghosts[std::size_t(r)] += near;
    }
  }
  return ghosts;
}

}  // namespace

TEST_CASE(
    "Counted ghosts are the particles within the communication distance of each sub-box - every particle owned once",
    "[domain]") {
  const gp::System s = solid_set_up();
  const double r_comm = gp::communication_distance(s);
  for (const char* text : {"1x1x1", "2x1x1", "3x1x1", "2x2x1", "2x2x2", "3x2x1"}) {
    const gp::ProcessorGrid grid = gp::parse_grid(text);
    INFO("grid " << text);
    const std::vector<gp::RankTraffic> t = gp::count_traffic(s, grid, r_comm);
    const std::vector<std::size_t> expected = ghosts_by_distance(s, grid, r_comm);
    REQUIRE(t.size() == std::size_t(grid.ranks()));
    std::size_t owned = 0;
    for (std::size_t r = 0; r < t.size(); ++r) {
      INFO("rank " << r);
      owned += t[r].owned;
      CHECK(t[r].owned > 0);
      CHECK(t[r].ghosts == expected[r]);
    }
    CHECK(owned == s.size());
  }
}

TEST_CASE(
    "Counted communication is what the decomposition does - owned ghosts and forward bytes of every rank on 2 3 4 and "
    "8 ranks",
    "[domain][mpi]") {
  const gp::System s = solid_set_up();
  const double r_comm = gp::communication_distance(s);
  for (const char* text : {"2x1x1", "3x1x1", "2x2x1", "2x2x2"}) {
    const gp::ProcessorGrid grid = gp::parse_grid(text);
    INFO("grid " << text);
    const std::vector<gp::RankTraffic> t = gp::count_traffic(s, grid, r_comm);
    const std::vector<RankCounts> run = probe_counts(grid, "solid", 1);
    for (std::size_t r = 0; r < t.size(); ++r) {
      INFO("rank " << r);
      // one step that builds no contact list: the ghosts chosen at the
      // call's start are the ones forwarded (the solid's list lasts tens of steps)
      REQUIRE(run[r].builds == 0);
      CHECK(run[r].owned == double(t[r].owned));
      CHECK(run[r].ghosts == double(t[r].ghosts));
      CHECK(run[r].forward_bytes == double(t[r].forward_bytes()));
    }
  }
}

TEST_CASE("Particles migrate to neighbouring sub-boxes only - a flip of the box migrates through all ranks",
          "[domain][mpi]") {
  // 4 sub-boxes along a: ranks 0 and 2 are not neighbours, so a migration
  // between them would need the all-to-all (the bits are the decomposition
  // tests'; here which exchange ran)
  const gp::ProcessorGrid grid = gp::parse_grid("4x1x1");
  double builds = 0, arrived = 0, far = 0;
  // the drifting gas crosses several sub-boxes in 300 steps, one build at a time
  for (const RankCounts& r : probe_counts(grid, "drifting", 300)) {
    builds += r.builds;
    arrived += r.arrived;
    far += r.far_migrations;
  }
  CHECK(builds > 0);
  CHECK(arrived > 0);  // particles did change owner, to neighbours
  CHECK(far == 0);
  // the sheared box's tilt flips within 300 steps: fractional a moves by b's
  double tilted_far = 0;
  for (const RankCounts& r : probe_counts(grid, "tilted", 300)) tilted_far += r.far_migrations;
  CHECK(tilted_far > 0);
}

TEST_CASE("A rank count that factors into no grid that fits is refused naming the most ranks below it that fit",
          "[domain]") {
  // a cube of 32 d with 2.1 d to keep fits 15 sub-boxes per edge: 3,375
  // ranks in all, but 1,024 = 2^10 needs 16 along one edge
  const gp::Box cube = gp::Box::cube(32.0);
  CHECK(gp::largest_rank_count(cube, 2.1) == 3375);
  CHECK_THROWS_WITH(gp::choose_grid(cube, 2.1, 1024), Catch::Contains("no grid of 1024 ranks fits") &&
                                                          Catch::Contains("at most 3375 ranks fit") &&
                                                          Catch::Contains("the most ranks up to 1024 that fit: 1014"));
  // and the grid named does fit
  CHECK(gp::grid_misfit(cube, 2.1, gp::choose_grid(cube, 2.1, 1014)).empty());
}
