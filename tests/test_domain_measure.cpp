// `grainpress measure` under mpirun (campaign/cli/measure.cpp): moduli
// stepped decomposed over the ranks print one process's numbers to the bit
// (its JSON holds the shortest round-trip form of every double); phi and
// strains, computed by rank 0 over the whole system, too; a grid too fine
// for the scene and a broken state stop every rank with a message, never
// a hang.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "campaign_fixture.hpp"
#include "core/io/lammps_data.hpp"
#include "domain_scenes.hpp"

using namespace gp_test;
using namespace gp::test;

TEST_CASE("grainpress measure under mpirun gives one process's moduli phi and strains on 1 2 and 3 ranks",
          "[mpi][domain][cli]") {
  const fs::path dir = scratch_dir("domain_measure");
  // the domain scenes' yielding solid: moving, with contacts that the
  // moduli's ramps rebuild (particles migrate between sub-boxes)
  const std::string data = (dir / "solid.data").string();
  gp::write_lammps_data(gp::test::yielding_solid(3), data);
  const std::string moduli =
      "measure moduli --data " + data + " --eps-p 0.005 --steps 60 --samples 6 --relax 20 --threads 1 --json";
  const std::string phi = "measure phi --data " + data + " --points 200000 --threads 1 --json";
  const std::string strains = "measure strains --data " + data + " --threads 1 --json";
  for (const std::string& args : {moduli, phi, strains}) {
    INFO(args);
    const Output one = grainpress_on(dir, 0, args);
    INFO(one.err);
    REQUIRE(one.rc == 0);
    REQUIRE(one.out.find("{\"file\"") == 0);
    for (int np : {1, 2, 3}) {
      INFO("np = " << np);
      const Output p = grainpress_on(dir, np, args);
      INFO(p.err);
      REQUIRE(p.rc == 0);
      CHECK(p.out == one.out);  // printed once, by rank 0, with every bit
    }
  }
}

TEST_CASE("grainpress measure moduli under mpirun refuses a grid too fine and stops every rank on a bad data file",
          "[mpi][domain][cli][faults]") {
  const fs::path dir = scratch_dir("domain_measure_faults");
  const std::string data = (dir / "solid.data").string();
  gp::write_lammps_data(gp::test::yielding_solid(3), data);
  // 7 ranks: 7x1x1 leaves sub-boxes of 1.6 d, thinner than the 1.8 d the scene needs
  const Output refused = grainpress_on(dir, 7, "measure moduli --data " + data + " --steps 20 --samples 4 --threads 1");
  CHECK(refused.rc != 0);
  CHECK(refused.out.empty());
  CHECK_THAT(refused.err,
             Catch::Contains("no grid of 7 ranks fits this scene") && Catch::Contains("at most 216 ranks fit"));
  // two bonded particles at the same place: the reader's error, naming file
  // and line, on a rank stops them all
  gp::System broken = gp::test::yielding_solid(3);
  broken.particles.x[1] = broken.particles.x[0];
  const std::string bad = (dir / "broken.data").string();
  gp::write_lammps_data(broken, bad);
  const Output stopped = grainpress_on(dir, 2, "measure moduli --data " + bad + " --steps 20 --samples 4 --threads 1");
  CHECK(stopped.rc != 0);
  CHECK(stopped.out.empty());
  CHECK_THAT(stopped.err, Catch::Contains("broken.data:") && Catch::Contains("expected a bond of positive length"));
}
