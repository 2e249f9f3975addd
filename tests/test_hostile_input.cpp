// Hostile sizes: inputs built to exhaust memory or time (a data file with a
// 64 MiB line, a header claiming 10^18 atoms, a YAML alias bomb, counts near
// 2^64) are refused quickly, within a bounded memory, naming the file, the
// line and the limit; and the crash inputs the fuzz targets found
// (tests/fuzz/regressions/) are replayed through the readers they broke.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "campaign/checkpoint/checkpoint.hpp"
#include "campaign/spec/load_campaign.hpp"
#include "core/io/lammps_data.hpp"
#include "core/system/system.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path source_dir = fs::path(GP_TEST_DIR).parent_path();

fs::path scratch_dir() {
  const fs::path dir = fs::temp_directory_path() / ("gp_hostile_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

fs::path scratch(const std::string& name, const std::string& text) {
  const fs::path p = scratch_dir() / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// Peak resident memory since the last reset, in bytes (Linux: VmHWM, reset by
// writing 5 to /proc/self/clear_refs). -1 if the kernel does not offer it.
long long peak_rss_bytes() {
  std::ifstream in("/proc/self/status");
  for (std::string l; std::getline(in, l);)
    if (l.rfind("VmHWM:", 0) == 0) return std::stoll(l.substr(6)) * 1024;
  return -1;
}
long long current_rss_bytes() {
  std::ifstream in("/proc/self/status");
  for (std::string l; std::getline(in, l);)
    if (l.rfind("VmRSS:", 0) == 0) return std::stoll(l.substr(6)) * 1024;
  return -1;
}
bool reset_peak_rss() {
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
  f.flush();
  return f.good();
}

// The message of the DataFileError that reading `path` throws ("" if none).
std::string data_error(const fs::path& path) {
  try {
    gp::read_lammps_data(path.string());
  } catch (const gp::DataFileError& e) {
    return e.what();
  }
  return "";
}

std::string small_header(const std::string& atoms_line) {
  return "hostile header\n\n" + atoms_line +
         "\n1 atom types\n\n0 4 xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi\n\n"
         "Atoms # bond\n\n1 1 1 0.5 0.5 0.5\n";
}

struct Run {
  int status;
  std::string out;
  double seconds;
};

// A backstop against a hang, not a measure of speed. Each test below
// checks the work it guards where the code shows it (the nodes walked, the
// memory held, where a stop came) and says at its bound what the failure
// cost: up to 35 s or for ever, against milliseconds to a tenth of a second
// now, so 10 s stays clear of both on a slow or loaded machine.
constexpr double hang_seconds = 10.0;

Run run_binary(const std::string& args) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string cmd = std::string(GP_BINARY) + " " + args + " 2>&1";
  FILE* f = ::popen(cmd.c_str(), "r");
  REQUIRE(f != nullptr);
  std::string out;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, f)) out.append(buf, n);
  const int st = ::pclose(f);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out, s};
}

}  // namespace

TEST_CASE("A data file with a 64 MiB line is refused at that line within 16 MiB of memory", "[io][hostile]") {
  // Line 3 is 64 MiB of "1 " (what a runaway script writes); before the
  // limit it cost about 37 times that (2.4 GB) and ended in std::bad_alloc.
  const fs::path p = scratch_dir() / "long_line.data";
  {
    std::ofstream out(p, std::ios::binary);
    out << "long line\n\n";
    const std::string chunk(1 << 20, ' ');
    std::string ones = chunk;
    for (std::size_t k = 0; k < ones.size(); k += 2) ones[k] = '1';
    for (int k = 0; k < 64; ++k) out << ones;
    out << " atoms\n";
    REQUIRE(out.good());
  }
  const bool can_measure = reset_peak_rss();
  const long long before = current_rss_bytes();
  const auto t0 = std::chrono::steady_clock::now();
  const std::string msg = data_error(p);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const long long peak = peak_rss_bytes();
  fs::remove(p);
  // At most 400 characters: the reader before the limit quoted the whole line.
  const std::string shown = msg.substr(0, 400);
  INFO(shown);
  CHECK(shown == p.string() +
                     ":3: line longer than 65536 bytes (no line of a data file is longer than a few "
                     "hundred; is this a data file?)");
  // The work is the memory held, checked below (reading the whole line cost
  // 2.4 GB, a 1 GiB one ended in std::bad_alloc); the clock guards a hang.
  CHECK(seconds < hang_seconds);
  if (can_measure && before > 0 && peak > 0) {
    INFO("peak RSS above the start: " << (peak - before) / 1024 << " KiB");
    // 16 MiB: the reader holds one 64 KiB read buffer and one line of at most
    // 64 KiB; the rest is headroom for the allocator and the test itself.
    CHECK(peak - before < (16ll << 20));
  } else {
    WARN("peak RSS cannot be reset on this kernel: memory bound not measured");
  }
}

TEST_CASE("A data file line with more columns than any section has is refused naming the line", "[io][hostile]") {
  // 30000 one-digit columns in a 60 kB line (under the line limit): each
  // word was a std::string of its own, 32 bytes for 2 bytes of input.
  std::string many;
  for (int k = 0; k < 30000; ++k) many += "1 ";
  const fs::path p = scratch("many_columns.data", small_header("1 atoms") + many + "\n");
  const std::string msg = data_error(p);
  INFO(msg);
  CHECK(msg.rfind(p.string() + ":13: expected at most 64 columns, got more", 0) == 0);
}

TEST_CASE("A data file header with counts beyond the file or beyond 64 bits is refused at its line", "[io][hostile]") {
  struct Case {
    std::string line, expect;
  };
  const std::vector<Case> cases = {
      // 10^18 atoms: nothing may be sized by the count before it is checked.
      {"1000000000000000000 atoms",
       ":3: expected at most 12 atoms (one entry per line, and the file has 12 lines), got 1000000000000000000"},
      {"18446744073709551615 atoms", ":3: expected an integer count of atoms in column 1, got '18446744073709551615'"},
      {"18446744073709551616 atoms", ":3: expected an integer count of atoms in column 1, got '18446744073709551616'"},
      {"-1 atoms", ":3: expected a non-negative count of atoms, got -1"},
  };
  for (const Case& c : cases) {
    const fs::path p = scratch("counts.data", small_header(c.line));
    const std::string msg = data_error(p);
    INFO(c.line << ": " << msg);
    CHECK(msg == p.string() + c.expect);
  }
  // Bonds and atom types likewise (the count of a section's entries).
  const fs::path p = scratch("bonds.data", small_header("1 atoms\n9223372036854775807 bonds\n1 bond types"));
  const std::string msg = data_error(p);
  INFO(msg);
  CHECK(msg == p.string() +
                   ":4: expected at most 14 bonds (one entry per line, and the file has 14 lines), got "
                   "9223372036854775807");
}

TEST_CASE("A 500-byte YAML alias bomb is refused by validate and plan in well under a second", "[spec][hostile]") {
  // Nine anchors, each a list of nine aliases of the one before: 9^9 nodes
  // when expanded. yaml-cpp shares aliased nodes, so loading is cheap, but
  // every walk over the document (structure check, schema, spec reader)
  // expanded them, and validate ran for ever.
  const fs::path bomb = source_dir / "tests/bad_campaigns/alias_bomb.yaml";
  REQUIRE(fs::file_size(bomb) <= 500);
  for (const char* cmd : {"validate", "plan"}) {
    const Run r = run_binary(std::string(cmd) + " " + bomb.string());
    INFO(cmd << ": " << r.out);
    CHECK(r.status == 2);
    CHECK(r.out.rfind(bomb.string() + ":8:12: (top level): ", 0) == 0);
    // the work counted: the walk stopped at the budget of 20000 nodes (of
    // 9^9); before the budget it expanded them all and ran for ever
    CHECK(r.out.find("20000 nodes") != std::string::npos);
    CHECK(r.seconds < hang_seconds);
  }
}

TEST_CASE("Aliases within the node budget are read as the values they name", "[spec][hostile]") {
  // The budget counts expanded nodes: a campaign that reuses a block through
  // an anchor (a few hundred nodes) is unaffected.
  const fs::path p = scratch("anchored.yaml", R"(name: anchored
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: &e [1.0, 0.1]
protocol:
  schedule:
    - &seg {rate: 1.0e-4}
  stop:
    phi: 0.9
)");
  std::vector<gp::campaign::SpecError> errors = gp::campaign::validate_campaign(p.string());
  for (const auto& e : errors) UNSCOPED_INFO(e.str());
  CHECK(errors.empty());
}

TEST_CASE("Campaign counts near 2^64 are refused naming their field - never wrapped", "[spec][hostile]") {
  const std::string head = "name: big\nscene:\n  grains:\n    count: 8\n    radius: 3\n";
  const std::string tail = "protocol:\n  schedule:\n    - {rate: 1.0e-4}\n  stop:\n    phi: 0.9\n";
  struct Case {
    std::string name, text, path;
  };
  const std::vector<Case> cases = {
      {"count",
       "name: big\nscene:\n  grains:\n    count: 18446744073709551615\n    radius: 3\nsweep:\n  eps_p: [1.0]\n" + tail,
       "scene.grains.count"},
      {"replicas", head + "sweep:\n  eps_p: [1.0]\n  replicas: 18446744073709551615\n" + tail, "sweep.replicas"},
      {"seed", head + "sweep:\n  eps_p: [1.0]\n  seeds: [18446744073709551616]\n" + tail, "sweep.seeds[0]"},
      {"eps_p_count", head + "sweep:\n  eps_p: {from: 0.1, to: 1.0, count: 18446744073709551615}\n" + tail,
       "sweep.eps_p.count"},
      {"thermo_every", head + "sweep:\n  eps_p: [1.0]\n" + tail + "  thermo_every: 1e300\n", "protocol.thermo_every"},
  };
  for (const Case& c : cases) {
    const fs::path p = scratch(c.name + ".yaml", c.text);
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<gp::campaign::SpecError> errors;
    REQUIRE_NOTHROW(errors = gp::campaign::validate_campaign(p.string()));
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    bool named = false;
    for (const auto& e : errors) {
      UNSCOPED_INFO(e.str());
      named |= e.path == c.path && e.file == p.string();
    }
    INFO(c.name);
    CHECK(named);
    // nothing is generated from the count before it is checked: a count of
    // 2^64 used first runs for ever (or out of memory)
    CHECK(seconds < hang_seconds);
  }
}

TEST_CASE("A long list of seeds is checked for repeats - the repeat at its end named with its first place",
          "[spec][hostile]") {
  // 19000 distinct seeds (just under the node budget), then the same with a
  // repeat of the first at the end. The repeat check once compared every
  // pair: 1.8e8 comparisons of integers at this size, about 0.2 s (an
  // estimate), so no clock tells it from the map that replaced it; the node
  // budget keeps every list below 20000 items, which bounds that cost. What
  // is asserted is the answer, and no hang.
  std::string seeds = "[";
  for (int k = 0; k < 19000; ++k) seeds += std::string(k ? "," : "") + std::to_string(k);
  seeds += "]";
  const fs::path p = scratch("many_seeds.yaml",
                             "name: many\nscene:\n  grains:\n    count: 8\n    radius: 3\nsweep:\n"
                             "  eps_p: [1.0]\n  seeds: " +
                                 seeds + "\nprotocol:\n  schedule:\n    - {rate: 1.0e-4}\n  stop:\n    phi: 0.9\n");
  const auto t0 = std::chrono::steady_clock::now();
  const auto errors = gp::campaign::validate_campaign(p.string());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& e : errors) UNSCOPED_INFO(e.str());
  CHECK(errors.empty());
  CHECK(seconds < hang_seconds);
  const fs::path q = scratch("repeated_seed.yaml",
                             "name: many\nscene:\n  grains:\n    count: 8\n    radius: 3\nsweep:\n"
                             "  eps_p: [1.0]\n  seeds: " +
                                 seeds.substr(0, seeds.size() - 1) +
                                 ",0]\nprotocol:\n  schedule:\n    - {rate: 1.0e-4}\n  stop:\n"
                                 "    phi: 0.9\n");
  const auto repeated = gp::campaign::validate_campaign(q.string());
  REQUIRE(repeated.size() == 1);
  CHECK(repeated.front().path == "sweep.seeds[19000]");
  CHECK(repeated.front().str().find("expected distinct seeds, got 0 again (as in [0])") != std::string::npos);
}

TEST_CASE("A swept parameter with 400 values is checked without the cubic cost", "[spec][hostile]") {
  // Each value is checked on a copy of the document; the copies were clones
  // of the whole document (values included) merged into its node store, so
  // the time grew with the cube of the count (400 values: 35 s).
  std::string values;
  for (int k = 0; k < 400; ++k) values += std::string(k ? "," : "") + std::to_string(0.001 + 1e-9 * k);
  const fs::path p = scratch("many_values.yaml",
                             "name: t\nscene:\n  grains:\n    count: 8\n    radius: 3\nsweep:\n"
                             "  eps_p: [1.0]\n  parameters:\n    protocol.dt: [" +
                                 values +
                                 "]\nprotocol:\n  schedule:\n    - {rate: 1.0e-4}\n  stop:\n"
                                 "    phi: 0.9\n");
  const auto t0 = std::chrono::steady_clock::now();
  const auto errors = gp::campaign::validate_campaign(p.string());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& e : errors) UNSCOPED_INFO(e.str());
  CHECK(errors.empty());
  // The cubic form took 35 s here (0.1 s now); nothing counts the copies, so
  // the clock is the check, with the bound far from both.
  CHECK(seconds < hang_seconds);
}

TEST_CASE("Every crash input the fuzz targets found is refused with located errors", "[spec][io][hostile]") {
  // tests/fuzz/regressions/TARGET/: the inputs that once crashed a reader
  // or tripped a sanitizer under tests/fuzz/run.sh; each must now be an
  // ordinary error (or a valid input), never anything else.
  const fs::path dir = source_dir / "tests/fuzz/regressions";
  std::size_t replayed = 0;
  for (const auto& e : fs::directory_iterator(dir / "campaign")) {
    INFO(e.path().string());
    std::vector<gp::campaign::SpecError> errors;
    REQUIRE_NOTHROW(errors = gp::campaign::validate_campaign(e.path().string()));
    for (const auto& err : errors) {
      UNSCOPED_INFO(err.str());
      CHECK(err.file == e.path().string());
      CHECK(err.line >= 1);
      CHECK(err.column >= 1);
    }
    ++replayed;
  }
  for (const auto& e : fs::directory_iterator(dir / "lammps_data")) {
    if (e.path().filename().string().front() == '.') continue;  // .keep
    INFO(e.path().string());
    try {
      gp::read_lammps_data(e.path().string());
    } catch (const gp::DataFileError& err) {
      CHECK(std::string(err.what()).rfind(e.path().string() + ":", 0) == 0);
    }
    ++replayed;
  }
  for (const auto& e : fs::directory_iterator(dir / "checkpoint")) {
    if (e.path().filename().string().front() == '.') continue;
    INFO(e.path().string());
    try {
      gp::checkpoint::read_checkpoint(e.path());
    } catch (const gp::checkpoint::CheckpointError& err) {
      CHECK(std::string(err.what()).find(e.path().string()) != std::string::npos);
    }
    ++replayed;
  }
  CHECK(replayed >= 2);
  // The first one: a name of 98 UTF-8 continuation bytes, on which valijson's
  // character count read past its table.
  const fs::path utf8 = dir / "campaign/valijson_utf8_continuation_bytes.yaml";
  const auto errors = gp::campaign::validate_campaign(utf8.string());
  REQUIRE(!errors.empty());
  CHECK(errors.front().str() == utf8.string() +
                                    ":3:7: name: expected UTF-8 text, got the byte 0x9D at byte 2 that "
                                    "starts no valid character");
}

TEST_CASE("grainpress run stops at a SIGTERM while it loads a large sweep and runs nothing", "[spec][hostile]") {
  // 10^4 combinations of four swept parameters: checking them takes about
  // 4 s, during which the runner's handler only sets its flag; the loader
  // polls it.
  auto values = [](double a, double b) {
    std::string v = "[";
    for (int i = 0; i < 10; ++i) v += std::string(i ? "," : "") + std::to_string(a + (b - a) * i / 9);
    return v + "]";
  };
  const fs::path p = scratch("big_sweep.yaml",
                             "name: big\nscene:\n  grains:\n    count: 8\n    radius: 3\nsweep:\n"
                             "  eps_p: [1.0]\n  parameters:\n    protocol.dt: " +
                                 values(0.01, 0.02) + "\n    model.k: " + values(1, 2) +
                                 "\n    model.gamma: " + values(0.1, 0.2) + "\n    protocol.thermo_every: " +
                                 "[100,101,102,103,104,105,106,107,108,109]\n"
                                 "protocol:\n  schedule:\n    - {rate: 1.0e-4}\n  stop:\n    phi: 0.9\n");
  const fs::path out = scratch_dir() / "big_sweep.out";
  const fs::path workdir = scratch_dir() / "big_sweep_work";
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execl(GP_BINARY, GP_BINARY, "run", p.c_str(), "--workdir", workdir.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // 1 s: past start-up (0.05 s) and the first stages, well before the 4 s
  // of checks end.
  ::usleep(1000000);
  ::kill(pid, SIGTERM);
  const auto t0 = std::chrono::steady_clock::now();
  int st = 0;
  REQUIRE(::waitpid(pid, &st, 0) == pid);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  INFO(text);
  REQUIRE(WIFEXITED(st));
  CHECK(WEXITSTATUS(st) == 2);
  CHECK(text.find(p.string() + ":1:1: (top level): interrupted while loading") != std::string::npos);
  // The stop came mid-load (the message above says so), not after the 4 s
  // of checks; the clock only guards against a hang.
  CHECK(seconds < hang_seconds);
  CHECK(!fs::exists(workdir));
}
