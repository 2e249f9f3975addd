// mpirun -np 2: rank 0 schedules and owns the database, rank 1 runs the jobs
// and ships its rows; the database ends as after a one-rank run.
#include <catch2/catch.hpp>

#include "campaign_fixture.hpp"

using namespace gp_test;

TEST_CASE("A two-rank MPI run stores the same results as a one-rank run", "[mpi]") {
  const fs::path dir = scratch_dir("mpi");
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0, 0.02]"));
  REQUIRE(grainpress("run " + file.string() + " --workdir " + (dir / "one").string() + " --threads 1") == 0);
  // As root, Open MPI needs to be told; --oversubscribe for machines with fewer slots.
  // Open MPI's own allocations are never freed (LeakSanitizer in the debug
  // build reports them, none in grainpress): leak checks off for this run.
  const std::string mpirun =
      "ASAN_OPTIONS=detect_leaks=0 mpirun --allow-run-as-root --oversubscribe -x ASAN_OPTIONS -np 2 ";
  const std::string cmd = mpirun + GP_BINARY + " run " + file.string() + " --workdir " + (dir / "two").string() + " >" +
                          (dir / "mpi.log").string() + " 2>&1";
  REQUIRE(std::system(cmd.c_str()) == 0);
  const fs::path db = dir / "two" / "results.sqlite";
  CHECK(count(db, "SELECT COUNT(*) FROM jobs WHERE status = 'done' AND rank = 1") == 7);
  CHECK(results_of(dir / "one" / "results.sqlite") == results_of(db));
  std::string why;
  CHECK(same_final_states(dir / "one", dir / "two", &why));
  INFO(why);
}
