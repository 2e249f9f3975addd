// mpirun -np N grainpress run FILE --ranks-per-job 2: each compaction on a
// group of two ranks through the domain decomposition (runner.hpp, MPI).
// The tiny campaign of tests/test_mpi.cpp (a bulk solid, two eps_p sharing
// one trajectory, four measurements).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <set>

#include "campaign/cli/format.hpp"
#include "campaign_fixture.hpp"

using namespace gp_test;

namespace {

// As tests/test_mpi.cpp runs mpirun (root, oversubscribed, no leak checks of Open MPI's own allocations).
const std::string mpirun = "ASAN_OPTIONS=detect_leaks=0 mpirun --allow-run-as-root --oversubscribe -x ASAN_OPTIONS ";

std::string run_line(int np, const fs::path& file, const fs::path& work, const std::string& k, const fs::path& log,
                     const std::string& mpi_options = "") {
  return mpirun + mpi_options + " -np " + std::to_string(np) + " " + GP_BINARY + " run " + file.string() +
         " --workdir " + work.string() + " --ranks-per-job " + k + " >" + log.string() + " 2>&1";
}

int exit_status(int rc) { return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1; }

// The columns summed from the force tally (energies and virial): the
// decomposition adds every rank's unrounded exact sums and rounds once
// (domain/decomposition.hpp), so they too are one process's bits; they are
// compared on their own so that a failure names them.
const std::vector<std::string> tally_columns = {"pressure", "pxx", "pyy",    "pzz",      "pxy",
                                                "pxz",      "pyz", "e_bond", "e_contact"};

// Everything results_of compares, the time series without the tally columns.
std::string exact_part(const fs::path& db) {
  gp::store::Store s = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
  std::string out = gp::cli::to_csv(
      s.query("SELECT job_id, step, time, strain, phi, e_kinetic, contacts, frac_plastic, max_strain, phi_err, "
              "phi_points, rate, shared_from FROM timeseries ORDER BY job_id, step"));
  const std::string all = results_of(db);
  return out + all.substr(all.find("job_id,target_phi"));  // measurements, histograms, jobs as results_of has them
}

std::vector<std::vector<double>> tally_of(const fs::path& db) {
  gp::store::Store s = gp::store::Store::open(db.string(), gp::store::OpenMode::read_only);
  std::string cols;
  for (const std::string& c : tally_columns) cols += (cols.empty() ? "" : ", ") + c;
  std::vector<std::vector<double>> out;
  for (const auto& row : s.query("SELECT " + cols + " FROM timeseries ORDER BY job_id, step").rows) {
    out.emplace_back();
    for (const auto& v : row) out.back().push_back(std::stod(v.value));
  }
  return out;
}

struct Serial {
  fs::path dir, file, db;
};

Serial serial_run(const std::string& name) {
  Serial s;
  s.dir = scratch_dir(name);
  s.file = write_campaign(s.dir, tiny_campaign_text("[1.0, 0.02]"));
  REQUIRE(grainpress("run " + s.file.string() + " --workdir " + (s.dir / "one").string() + " --threads 1") == 0);
  s.db = s.dir / "one" / "results.sqlite";
  return s;
}

bool gone(const std::string& pid) {
  std::ifstream in("/proc/" + pid + "/stat");
  std::string line;
  if (!std::getline(in, line)) return true;
  const auto close = line.rfind(')');
  return close == std::string::npos || line.substr(close + 2, 1) == "Z";  // a zombie holds no lock any more
}

}  // namespace

TEST_CASE("Groups of two ranks store the rows of a one-process run - tallies included", "[mpi][groups]") {
  const Serial ref = serial_run("groups");
  const std::string exact = exact_part(ref.db);
  const auto tally = tally_of(ref.db);
  fs::path db2;
  for (const int np : {2, 4}) {
    // np 2: one group, whose leader also owns the database; np 4: two
    // groups, led by ranks 0 (which also schedules) and 2.
    INFO("mpirun -np " << np << " --ranks-per-job 2");
    const fs::path work = ref.dir / ("np" + std::to_string(np));
    REQUIRE(exit_status(std::system(
                run_line(np, ref.file, work, "2", ref.dir / ("np" + std::to_string(np) + ".log")).c_str())) == 0);
    const fs::path db = work / "results.sqlite";
    CHECK(exact_part(db) == exact);
    CHECK(tally_of(db) == tally);
    CHECK(count(db, "SELECT COUNT(*) FROM jobs WHERE status = 'done' AND rank IN " +
                        std::string(np == 2 ? "(0)" : "(0, 2)")) == 7);
    std::string why;
    CHECK(same_final_states(ref.dir / "one", work, &why));
    INFO(why);
    if (np == 2) db2 = db;
    // groups of the same size: the tallies too are the same bits
    else CHECK(results_of(db) == results_of(db2));
  }
}

TEST_CASE("With two groups of two ranks a branch starts in the other group before its trunk ends", "[mpi][groups]") {
  const Serial ref = serial_run("groups_branch");
  const fs::path work = ref.dir / "np4";
  REQUIRE(exit_status(std::system(run_line(4, ref.file, work, "2", ref.dir / "np4.log").c_str())) == 0);
  const fs::path db = work / "results.sqlite";
  CHECK(exact_part(db) == exact_part(ref.db));
  CHECK(tally_of(db) == tally_of(ref.db));
  // the groups' leaders are ranks 0 and 2
  CHECK(count(db,
              "SELECT COUNT(*) FROM jobs b, jobs t WHERE b.branched_from = t.id AND b.started < t.finished "
              "AND b.rank <> t.rank") == 1);
}

TEST_CASE("A SIGKILL of mpirun and its ranks mid-run then a rerun store the rows of an uninterrupted run",
          "[mpi][groups][resume]") {
  const Serial ref = serial_run("groups_kill");
  const fs::path whole = ref.dir / "whole";
  REQUIRE(exit_status(std::system(run_line(4, ref.file, whole, "2", ref.dir / "whole.log").c_str())) == 0);
  const std::string uninterrupted = results_of(whole / "results.sqlite");

  SECTION("the group's leader killed at a step (the testing hook): mpirun stops the rest") {
    const fs::path work = ref.dir / "hook";
    const int rc = exit_status(std::system(
        run_line(4, ref.file, work, "2", ref.dir / "hook1.log", "-x GRAINPRESS_TEST_KILL_AT=step:700").c_str()));
    CHECK(rc != 0);
    CHECK(count(work / "results.sqlite", "SELECT COUNT(*) FROM jobs WHERE status = 'done'") < 7);
    REQUIRE(exit_status(std::system(run_line(4, ref.file, work, "2", ref.dir / "hook2.log").c_str())) == 0);
    CHECK(results_of(work / "results.sqlite") == uninterrupted);
  }
  SECTION("killed on groups of two ranks and resumed on another split: one rank per job, then one group of two") {
    // a checkpoint is the gathered system, so any rank count resumes it (not a
    // group of three: the tiny scene is too small for three sub-boxes)
    for (const auto& [np, k] : {std::pair{2, "1"}, std::pair{2, "2"}}) {
      INFO("resumed with mpirun -np " << np << " --ranks-per-job " << k);
      const fs::path work = ref.dir / ("split" + std::to_string(np) + "k" + k);
      const int rc = exit_status(std::system(
          run_line(4, ref.file, work, "2", ref.dir / "split1.log", "-x GRAINPRESS_TEST_KILL_AT=step:700").c_str()));
      CHECK(rc != 0);
      CHECK(count(work / "results.sqlite", "SELECT COUNT(*) FROM jobs WHERE status = 'done'") < 7);
      REQUIRE(exit_status(std::system(run_line(np, ref.file, work, k, ref.dir / "split2.log").c_str())) == 0);
      CHECK(results_of(work / "results.sqlite") == uninterrupted);
    }
  }
  SECTION("mpirun and every rank killed at once once the first compaction has checkpointed past step 0") {
    const fs::path work = ref.dir / "tree";
    const fs::path pidfile = ref.dir / "mpirun.pid";
    // in the background; killed as soon as a checkpoint past step 0 exists
    REQUIRE(
        std::system(("(" + run_line(4, ref.file, work, "2", ref.dir / "tree1.log") + ") & echo $! >" + pidfile.string())
                        .c_str()) == 0);
    std::string pid;
    std::ifstream(pidfile) >> pid;
    REQUIRE(!pid.empty());
    const auto past_zero = [&] {
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(work / "checkpoints", ec))
        if (e.path().filename().string().find(".000000000000.") == std::string::npos && e.path().extension() == ".h5")
          return true;
      return false;
    };
    for (int i = 0; i < 6000 && !past_zero() && !gone(pid); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    // mpirun's children are the ranks; all of them at once, as a node failing
    std::system(("kill -KILL $(pgrep -P " + pid + ") " + pid + " 2>/dev/null").c_str());
    for (int i = 0; i < 2000 && !gone(pid); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the ranks' locks released with them
    CHECK(count(work / "results.sqlite", "SELECT COUNT(*) FROM jobs WHERE status = 'done'") < 7);
    REQUIRE(exit_status(std::system(run_line(4, ref.file, work, "2", ref.dir / "tree2.log").c_str())) == 0);
    CHECK(results_of(work / "results.sqlite") == uninterrupted);
  }
}

TEST_CASE("A --ranks-per-job that does not fit the world is refused with exit status 2", "[mpi][groups][cli]") {
  const fs::path dir = scratch_dir("groups_refused");
  const fs::path file = write_campaign(dir, tiny_campaign_text("[1.0]"));
  const fs::path log = dir / "refused.log";
  const auto said = [&] {
    std::ifstream in(log);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  // not a divisor of the world
  CHECK(exit_status(std::system(run_line(3, file, dir / "w", "2", log).c_str())) == 2);
  CHECK(said().find("--ranks-per-job 2 does not divide the 3 ranks") != std::string::npos);
  // more than the world
  CHECK(exit_status(std::system(run_line(2, file, dir / "w", "3", log).c_str())) == 2);
  CHECK(said().find("--ranks-per-job 3 is more than the 2 ranks") != std::string::npos);
  // zero, and not a number
  CHECK(exit_status(std::system(run_line(2, file, dir / "w", "0", log).c_str())) == 2);
  CHECK(exit_status(std::system(run_line(2, file, dir / "w", "two", log).c_str())) == 2);
  // no MPI
  CHECK(exit_status(std::system((std::string(GP_BINARY) + " run " + file.string() + " --workdir " +
                                 (dir / "w").string() + " --ranks-per-job 2 >" + log.string() + " 2>&1")
                                    .c_str())) == 2);
  CHECK(said().find("--ranks-per-job 2 needs MPI") != std::string::npos);
  // nothing ran
  CHECK(!fs::exists(dir / "w" / "results.sqlite"));
}

TEST_CASE("A scene too small for the group's ranks fails its compaction with the decomposition's message - not the run",
          "[mpi][groups]") {
  const fs::path dir = scratch_dir("groups_too_small");
  // a bulk cube of 4 d: sub-boxes of 2 ranks would be 2 d thick, below the communication distance (2.1 d)
  std::string text = tiny_campaign_text("[1.0]");
  text.replace(text.find("side: 6.0"), 9, "side: 4.0");
  const fs::path file = write_campaign(dir, text);
  const fs::path work = dir / "w";
  // exit status 1: a job failed, the others ran (its measurements wait for it)
  CHECK(exit_status(std::system(run_line(2, file, work, "2", dir / "run.log").c_str())) == 1);
  const fs::path db = work / "results.sqlite";
  CHECK(count(db, "SELECT COUNT(*) FROM jobs WHERE kind = 'build' AND status = 'done'") == 1);
  CHECK(count(db,
              "SELECT COUNT(*) FROM jobs WHERE kind = 'compact' AND status = 'failed' AND error LIKE "
              "'no grid of 2 ranks fits this scene%'") == 1);
}
