// Full disks and I/O errors (issue 25, item 7): a checkpoint, data file or
// dump that cannot be written gives one message naming the file and the
// cause and a non-zero exit, never a crash; nothing under the final name is
// partial, an older good file is kept, and a rerun once there is room again
// completes. Temporaries are per process and pruned only when stale.
//
// A full disk without root: RLIMIT_FSIZE, with SIGXFSZ ignored, makes write(2)
// fail with EFBIG at the limit exactly as a full disk makes it fail with
// ENOSPC (a short write, then an error), in this process or in a child (the
// limit and the ignored signal survive exec), without mounting anything. An
// LD_PRELOAD shim returning ENOSPC would fake the errno too, but needs a
// library built and loaded and misses writes made by system calls it does not
// wrap; the limit catches every write(2) of the process.
#include <hdf5.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "campaign/checkpoint/checkpoint.hpp"
#include "campaign/checkpoint/checkpoint_set.hpp"
#include "campaign_fixture.hpp"
#include "core/build/bulk_solid.hpp"
#include "core/io/io_error.hpp"
#include "core/io/lammps_dump.hpp"
#include "core/system/system.hpp"

using namespace gp;
using namespace gp::checkpoint;
using gp_test::scratch_dir;
namespace fs = std::filesystem;

namespace {

// Lowers this process's file-size limit (soft limit: raised back at the end,
// which needs no privilege) with SIGXFSZ ignored, so writes past it fail with EFBIG.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    REQUIRE(getrlimit(RLIMIT_FSIZE, &old_) == 0);
    old_handler_ = signal(SIGXFSZ, SIG_IGN);
    rlimit r = old_;
    r.rlim_cur = bytes;
    REQUIRE(setrlimit(RLIMIT_FSIZE, &r) == 0);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &old_);
    signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit old_{};
  sighandler_t old_handler_ = SIG_DFL;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs a shell line in a child whose files may grow to `limit` bytes at most
// (0: no limit), SIGXFSZ ignored; stdout and stderr to files. Returns the exit
// status, or -signal if a signal ended it (a crash).
int run_limited(const std::string& line, rlim_t limit, const fs::path& out, const fs::path& err) {
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    signal(SIGXFSZ, SIG_IGN);
    if (limit > 0) {
      rlimit r{};
      getrlimit(RLIMIT_FSIZE, &r);
      r.rlim_cur = limit;
      setrlimit(RLIMIT_FSIZE, &r);
    }
    const std::string cmd = "exec " + line + " >" + out.string() + " 2>" + err.string();
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -WTERMSIG(st);
}

const System& small_solid() {
  static const System s = bulk_solid(4.0, 1);  // ~80 particles: a checkpoint of some 60 kB
  return s;
}

bool any_temporary(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp") != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE(
    "A checkpoint write to a full disk throws naming the file and the cause - keeps the older file and leaves no "
    "temporary",
    "[checkpoint][io]") {
  const fs::path dir = scratch_dir("io_faults_ckpt");
  const fs::path file = dir / "a.h5";
  System s = small_solid();
  write_checkpoint(file, s, {});
  const std::string good = slurp(file);
  REQUIRE(good.size() > 16384);
  s.step = 7;  // a different state for the failed write
  std::string message;
  {
    const FileSizeLimit limit(16384);  // below the file's size: the write fails part-way
    try {
      write_checkpoint(file, s, {});
    } catch (const CheckpointError& e) {
      message = e.what();
    }
  }
  INFO(message);
  CHECK(message.find(file.string()) != std::string::npos);
  CHECK(message.find(std::strerror(EFBIG)) != std::string::npos);
  CHECK(slurp(file) == good);
  CHECK(read_checkpoint(file).system.step == 0);
  CHECK(!any_temporary(dir));
  // every HDF5 identifier closed: none is left for HDF5's exit handler to trip over
  CHECK(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) == 0);
  // and with room again the same write succeeds
  write_checkpoint(file, s, {});
  CHECK(read_checkpoint(file).system.step == 7);
}

TEST_CASE("The ENOSPC - EDQUOT and EFBIG errors are reported as a full disk - a quota and a file-size limit",
          "[checkpoint][io]") {
  CHECK(io_error_text(ENOSPC) == "disk full (" + std::string(std::strerror(ENOSPC)) + ")");
  CHECK(io_error_text(EDQUOT).rfind("disk quota exceeded", 0) == 0);
  CHECK(io_error_text(EFBIG).find(std::strerror(EFBIG)) != std::string::npos);
  CHECK(io_error_text(EIO) == std::strerror(EIO));
}

TEST_CASE("A checkpoint's temporary is named after the host and the process", "[checkpoint][io]") {
  const std::string t = temporary_path("/w/j.000000000001.h5").string();
  const std::string head = "/w/j.000000000001.h5.tmp.";
  REQUIRE(t.rfind(head, 0) == 0);
  const std::string pid = "." + std::to_string(getpid());
  CHECK(t.ends_with(pid));
  const std::string host = t.substr(head.size(), t.size() - head.size() - pid.size());
  CHECK(!host.empty());
  CHECK(host.find('.') == std::string::npos);
}

TEST_CASE(
    "prune removes stale temporaries - old names - dead or own processes - old files - and keeps a live process's",
    "[checkpoint][io]") {
  const fs::path dir = scratch_dir("io_faults_prune");
  const CheckpointSet set(dir, "job1");
  System s = small_solid();
  set.write(s, {});
  const std::string mine = temporary_path(set.path_for(5)).string();
  const std::string host_part = mine.substr(0, mine.rfind('.'));  // ...h5.tmp.<host>
  // a pid no process has: a child that has exited and been waited for
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  waitpid(dead, nullptr, 0);
  const fs::path old_name = set.path_for(1).string() + ".tmp";  // earlier versions, jobs.cpp's kill hook
  const fs::path own = mine;
  const fs::path dead_one = host_part + "." + std::to_string(dead);
  const fs::path live = host_part + "." + std::to_string(getppid());  // a live process of this host
  const fs::path other_host_new = set.path_for(6).string() + ".tmp.otherhost.12345";
  const fs::path other_host_old = set.path_for(7).string() + ".tmp.otherhost.12346";
  const fs::path other_job = dir / ("job2.000000000001.h5.tmp.otherhost.1");
  for (const fs::path& p : {old_name, own, dead_one, live, other_host_new, other_host_old, other_job})
    std::ofstream(p) << "half-written";
  fs::last_write_time(other_host_old, fs::file_time_type::clock::now() - std::chrono::hours(2));
  set.prune(3);
  CHECK(!fs::exists(old_name));
  CHECK(!fs::exists(own));
  CHECK(!fs::exists(dead_one));
  CHECK(!fs::exists(other_host_old));
  CHECK(fs::exists(live));
  CHECK(fs::exists(other_host_new));
  CHECK(fs::exists(other_job));  // another job's files are not this set's to prune
  CHECK(set.list().size() == 1);
}

TEST_CASE(
    "A campaign on a full disk fails its job with the cause - no crash - and the rerun with room completes with the "
    "same rows",
    "[run][io]") {
  using gp_test::results_of;
  const fs::path dir = scratch_dir("io_faults_run");
  const fs::path file = gp_test::write_campaign(dir, gp_test::tiny_campaign_text("[1.0]", "[0.665]"));
  const std::string bin = GP_BINARY;
  const fs::path ref = dir / "ref", work = dir / "full";
  REQUIRE(run_limited(bin + " run " + file.string() + " --workdir " + ref.string() + " --threads 1", 0, dir / "out",
                      dir / "err") == 0);
  // room for the database (some 80 kB) but not for the scene (some 200 kB)
  std::uintmax_t scene = 0;
  for (const auto& e : fs::directory_iterator(ref / "scenes")) scene = std::max(scene, fs::file_size(e.path()));
  REQUIRE(scene > 2 * fs::file_size(ref / "results.sqlite"));
  const int rc = run_limited(bin + " run " + file.string() + " --workdir " + work.string() + " --threads 1",
                             rlim_t(scene - 4096), dir / "out", dir / "err");
  const std::string err = slurp(dir / "err");
  INFO(err);
  CHECK(rc == 1);  // a job failed (campaign/run/runner.hpp), not a crash
  CHECK(err.find(std::strerror(EFBIG)) != std::string::npos);
  CHECK(err.find((work / "scenes").string()) != std::string::npos);
  CHECK(!any_temporary(work / "scenes"));
  // space freed: the rerun completes with the uninterrupted run's rows
  CHECK(run_limited(bin + " run " + file.string() + " --workdir " + work.string() + " --threads 1", 0, dir / "out",
                    dir / "err") == 0);
  CHECK(results_of(ref / "results.sqlite") == results_of(work / "results.sqlite"));
}

TEST_CASE("grainpress build --out on a full disk exits 2 naming the file and the cause and keeps the older file",
          "[cli][io]") {
  const fs::path dir = scratch_dir("io_faults_build");
  const std::string bin = GP_BINARY;
  const fs::path out = dir / "b.data";
  const std::string line = bin + " build bulk --side 4 --phi-points 0 --threads 1 --out " + out.string();
  REQUIRE(run_limited(line, 0, dir / "out", dir / "err") == 0);
  const std::string good = slurp(out);
  REQUIRE(good.size() > 8192);  // some 13 kB: 79 particles, 606 bonds
  const int rc = run_limited(line + " --seed 2", 4096, dir / "out", dir / "err");
  const std::string err = slurp(dir / "err");
  INFO(err);
  CHECK(rc == 2);
  CHECK(err.find(out.string()) != std::string::npos);
  CHECK(err.find(std::strerror(EFBIG)) != std::string::npos);
  CHECK(slurp(out) == good);
  CHECK(!any_temporary(dir));
  SECTION("a new file is not created at all") {
    const fs::path fresh = dir / "new.data";
    CHECK(run_limited(bin + " build bulk --side 4 --phi-points 0 --threads 1 --out " + fresh.string(), 4096,
                      dir / "out", dir / "err") == 2);
    CHECK(!fs::exists(fresh));
  }
}

TEST_CASE("grainpress md --dump on a full disk fails naming the file and the cause and keeps the older dump",
          "[cli][io]") {
  const fs::path dir = scratch_dir("io_faults_md");
  const std::string bin = GP_BINARY;
  REQUIRE(run_limited(bin + " build bulk --side 4 --phi-points 0 --threads 1 --out " + (dir / "b.data").string(), 0,
                      dir / "out", dir / "err") == 0);
  const fs::path dump = dir / "b.dump";
  const std::string previous = "ITEM: TIMESTEP\n0\n(the dump of an earlier run)\n";
  std::ofstream(dump) << previous;
  // the table on stdout (three rows) fits in 4 kB, the dump of 79 particles (some 16 kB) does not
  const int rc =
      run_limited(bin + " md --data " + (dir / "b.data").string() + " --steps 4 --threads 1 --dump " + dump.string(),
                  4096, dir / "out", dir / "err");
  const std::string err = slurp(dir / "err");
  INFO(err);
  CHECK(rc == 2);
  CHECK(err.find(dump.string()) != std::string::npos);
  CHECK(err.find(std::strerror(EFBIG)) != std::string::npos);
  CHECK(slurp(dump) == previous);
  CHECK(!any_temporary(dir));
}

TEST_CASE("A dump frame appended on a full disk is cut off again: the earlier frames stay whole", "[io]") {
  const fs::path dir = scratch_dir("io_faults_append");
  const fs::path dump = dir / "a.dump";
  write_lammps_dump(small_solid(), dump.string());
  const std::string one = slurp(dump);
  std::string message;
  {
    const FileSizeLimit limit(one.size() + one.size() / 2);  // room for half a frame more
    try {
      write_lammps_dump(small_solid(), dump.string(), true);
    } catch (const std::exception& e) {
      message = e.what();
    }
  }
  INFO(message);
  CHECK(message.find(dump.string()) != std::string::npos);
  CHECK(message.find(std::strerror(EFBIG)) != std::string::npos);
  CHECK(slurp(dump) == one);
}
