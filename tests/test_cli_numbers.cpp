// Numeric options and non-finite results (issue 25, items 9 and 10): every
// numeric option of md, measure, build and export is refused when it is NaN,
// infinite, out of range or a count beyond its bound, with a message naming
// the option and the value and exit status 2; a broken state (two particles
// at the same place) never gives a NaN result with exit 0, and md never
// prints a non-finite row.
#include <sys/wait.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "campaign_fixture.hpp"
#include "core/measure/packing_fraction.hpp"
#include "core/system/system.hpp"

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Result {
  int status = -1;
  std::string out, err;
};

// Runs grainpress with the arguments (a shell line), stdout and stderr to files.
Result grainpress(const fs::path& dir, const std::string& args) {
  const std::string cmd =
      std::string(GP_BINARY) + " " + args + " >" + (dir / "out").string() + " 2>" + (dir / "err").string();
  const int rc = std::system(cmd.c_str());
  Result r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = slurp(dir / "out");
  r.err = slurp(dir / "err");
  return r;
}

// A small bonded solid as a data file; the same with an atom moved onto
// atom `a` of the first bond, once one not bonded to it (an overlap at
// distance 0: the contact force's direction is 0/0) and once its partner
// in that bond (a bond of length 0).
struct Files {
  fs::path dir, good, broken, zero_bond;
};

std::vector<std::string> words(const std::string& l) {
  std::istringstream w(l);
  std::vector<std::string> c;
  for (std::string t; w >> t;) c.push_back(t);
  return c;
}

// The data file's lines with atom `b` moved onto atom `a` (image flags 0).
std::string moved_onto(const std::vector<std::string>& lines, const std::string& a, const std::string& b) {
  std::string xyz_a;
  std::size_t line_b = 0;
  bool atoms = false;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (lines[k].rfind("Atoms", 0) == 0) atoms = true;
    else if (lines[k].rfind("Velocities", 0) == 0 || lines[k].rfind("Bonds", 0) == 0) atoms = false;
    const auto c = words(lines[k]);
    if (!atoms || c.size() < 6) continue;
    if (c[0] == a) xyz_a = c[3] + " " + c[4] + " " + c[5];
    if (c[0] == b) line_b = k;
  }
  REQUIRE(!xyz_a.empty());
  REQUIRE(line_b > 0);
  std::string out;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const auto c = words(lines[k]);
    out += (k == line_b ? c[0] + " " + c[1] + " " + c[2] + " " + xyz_a : lines[k]) + "\n";
  }
  return out;
}

const Files& files() {
  static const Files f = [] {
    Files f;
    f.dir = gp_test::scratch_dir("cli_numbers");
    f.good = f.dir / "b.data";
    f.broken = f.dir / "overlap.data";
    f.zero_bond = f.dir / "zero_bond.data";
    const Result r = grainpress(f.dir, "build bulk --side 4 --phi-points 0 --threads 1 --out " + f.good.string());
    REQUIRE(r.status == 0);
    std::vector<std::string> lines;
    {
      std::istringstream in(slurp(f.good));
      for (std::string l; std::getline(in, l);) lines.push_back(l);
    }
    // bonds: id type i j # r0 e_p activated
    std::vector<std::pair<std::string, std::string>> bonds;
    for (std::size_t k = 0; k < lines.size(); ++k)
      if (lines[k].rfind("Bonds", 0) == 0)
        for (std::size_t j = k + 1; j < lines.size(); ++j) {
          const auto c = words(lines[j].substr(0, lines[j].find('#')));
          if (c.size() == 4) bonds.emplace_back(c[2], c[3]);
        }
    REQUIRE(!bonds.empty());
    const std::string a = bonds[0].first;
    std::string unbonded;
    for (int id = 1; id < 80 && unbonded.empty(); ++id) {
      const std::string b = std::to_string(id);
      bool bonded = b == a;
      for (const auto& [i, j] : bonds) bonded |= (i == a && j == b) || (i == b && j == a);
      if (!bonded) unbonded = b;
    }
    REQUIRE(!unbonded.empty());
    std::ofstream(f.broken) << moved_onto(lines, a, unbonded);
    std::ofstream(f.zero_bond) << moved_onto(lines, a, bonds[0].second);
    return f;
  }();
  return f;
}

// The command is refused before it runs: exit 2, the option and the value named.
void refused(const std::string& args, const std::string& option, const std::string& value) {
  INFO(args);
  const Result r = grainpress(files().dir, args);
  INFO(r.err);
  CHECK(r.status == 2);
  CHECK(r.err.find(option + ": value '" + value + "'") != std::string::npos);
  CHECK(r.out.empty());
}

}  // namespace

TEST_CASE("A NaN numeric option is refused naming the option and the value - exit 2", "[cli]") {
  const std::string d = files().good.string();
  refused("md --data " + d + " --steps 5 --dt nan", "--dt", "nan");
  refused("md --data " + d + " --steps 5 --eps-p nan", "--eps-p", "nan");
  refused("md --data " + d + " --steps 5 --rate nan", "--rate", "nan");
  refused("md --data " + d + " --steps 5 --skin nan", "--skin", "nan");
  refused("measure strains --data " + d + " --eps-p nan", "--eps-p", "nan");
  refused("measure strains --data " + d + " --linear-min nan", "--linear-min", "nan");
  refused("measure moduli --data " + d + " --bulk-strain nan", "--bulk-strain", "nan");
  refused("measure moduli --data " + d + " --samples nan", "--samples", "nan");  // CLI::Range let NaN through
  refused("build bulk --side nan --out " + (files().dir / "x.data").string(), "--side", "nan");
  refused("build grain --radius nan --out " + (files().dir / "x.data").string(), "--radius", "nan");
  refused("build packing --grains 2 --radius 3 --pressure nan --out " + (files().dir / "x.data").string(), "--pressure",
          "nan");
  refused("export --job j --out x.dump --target nan", "--target", "nan");
  CHECK(!fs::exists(files().dir / "x.data"));
}

TEST_CASE("An infinite or absurd numeric option is refused naming the option and the value - exit 2", "[cli]") {
  const std::string d = files().good.string();
  refused("md --data " + d + " --steps 5 --dt inf", "--dt", "inf");
  refused("md --data " + d + " --steps 5 --dt -0.1", "--dt", "-0.1");
  refused("md --data " + d + " --steps 5 --skin 1000", "--skin", "1000");  // the campaign schema's bound: 5 d
  refused("md --data " + d + " --steps 5 --rate -inf", "--rate", "-inf");
  refused("measure moduli --data " + d + " --dt 1e400", "--dt", "1e400");  // beyond a double
  refused("measure strains --data " + d + " --log-max inf", "--log-max", "inf");
  refused("build grain --radius 1e9 --out " + (files().dir / "x.data").string(), "--radius", "1e9");
}

TEST_CASE("A count near 2^64 - negative or not whole is refused naming the option and the value - exit 2", "[cli]") {
  const std::string d = files().good.string();
  refused("measure phi --data " + d + " --points 18446744073709551615", "--points", "18446744073709551615");
  refused("measure phi --data " + d + " --points 18446744073709551616", "--points", "18446744073709551616");
  refused("measure phi --data " + d + " --seed -1", "--seed", "-1");  // an unsigned option took it as 2^64 - 1
  refused("measure phi --data " + d + " --points 1.5", "--points", "1.5");
  refused("md --data " + d + " --steps 9223372036854775807", "--steps", "9223372036854775807");
  refused("md --data " + d + " --steps 5 --threads 100000", "--threads", "100000");
  refused("build packing --grains 18446744073709551615 --radius 3 --out x.data", "--grains", "18446744073709551615");
  refused("build bulk --side 4 --phi-points 18446744073709551615 --out x.data", "--phi-points", "18446744073709551615");
  refused("run x.yaml --threads 100000", "--threads", "100000");
  refused("run x.yaml --threads nan", "--threads", "nan");
}

TEST_CASE("Every usage error exits 2 - an unknown option - a missing one - and --help exits 0", "[cli]") {
  const std::string d = files().good.string();
  CHECK(grainpress(files().dir, "md --data " + d).status == 2);  // --steps missing
  CHECK(grainpress(files().dir, "md --data " + d + " --steps 1 --no-such-option").status == 2);
  CHECK(grainpress(files().dir, "md --help").status == 0);
}

TEST_CASE("A state with two particles at the same place gives no NaN result: measure and md fail naming the cause",
          "[cli]") {
  const std::string b = files().broken.string();
  SECTION("measure moduli") {
    const Result r = grainpress(files().dir, "measure moduli --threads 1 --data " + b);
    INFO(r.err);
    CHECK(r.status == 2);
    CHECK(r.err.find("pressure") != std::string::npos);
    CHECK(r.err.find("overlapping particles") != std::string::npos);
    CHECK(r.out.find("nan") == std::string::npos);
  }
  SECTION("measure moduli --json") {
    const Result r = grainpress(files().dir, "measure moduli --json --threads 1 --data " + b);
    CHECK(r.status == 2);
    CHECK(r.out.empty());  // no object of nulls
  }
  SECTION("md: no row at all, exit 3 with the step and the cause") {
    const Result r = grainpress(files().dir, "md --steps 5 --threads 1 --data " + b);
    INFO(r.err);
    CHECK(r.status == 3);
    CHECK(r.err.find("non-finite at step 0") != std::string::npos);
    CHECK(r.err.find("two at the same place") != std::string::npos);
    CHECK(r.out.find("nan") == std::string::npos);
    CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);  // the header only
  }
  SECTION("measure phi and strains of it are finite and succeed (no contact force enters them)") {
    const Result phi = grainpress(files().dir, "measure phi --points 10000 --threads 1 --data " + b);
    INFO(phi.err);
    CHECK(phi.status == 0);
    CHECK(phi.out.find("nan") == std::string::npos);
    const Result st =
        grainpress(files().dir, "measure strains --threads 1 --data " + b + " --reference " + files().good.string());
    INFO(st.err);
    CHECK(st.status == 0);
    CHECK(st.out.find("nan") == std::string::npos);
  }
  SECTION("a bonded pair at the same place (r0 = 0 in the reference) is refused naming the file") {
    const std::string z = files().zero_bond.string();
    for (const std::string& args : {"measure strains --threads 1 --data " + files().good.string() + " --reference " + z,
                                    "measure moduli --threads 1 --data " + z, "md --steps 5 --threads 1 --data " + z}) {
      INFO(args);
      const Result r = grainpress(files().dir, args);
      INFO(r.err);
      CHECK(r.status == 2);
      CHECK(r.err.find(z + ":") != std::string::npos);
      CHECK(r.out.find("nan") == std::string::npos);
    }
  }
}

TEST_CASE("measure_phi refuses more than 2^53 points instead of counting none", "[phi][cli]") {
  // (points + 4095) / 4096 blocks wrapped to 0 for points near 2^64: phi = 0
  gp::System s;
  s.box = gp::Box::cube(2.0);
  s.particles.add(1, {1.0, 1.0, 1.0});
  gp::PhiOptions o;
  o.points = std::numeric_limits<std::size_t>::max();
  CHECK_THROWS_AS(gp::measure_phi(s, o), std::invalid_argument);
  o.points = (std::size_t(1) << 53) + 1;
  CHECK_THROWS_AS(gp::measure_phi(s, o), std::invalid_argument);
}
