// A data file's bond history and edges (issue 23): write_lammps_data puts
// each bond's r0, e_p and activation flag in its line's comment and each
// edge in its axis line's, and read_lammps_data restores them to the bit; a
// file without them reads as before (r0 = length at load, e_p = 0); a
// malformed comment is refused naming the file, the line and the field; a
// write that fails says why.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/lammps_data.hpp"
#include "core/system/system.hpp"
#include "scenes.hpp"

namespace fs = std::filesystem;
using namespace gp;

namespace {

fs::path scratch() {
  const fs::path p = fs::temp_directory_path() / ("gp_bond_history_" + std::to_string(getpid()));
  fs::create_directories(p);
  return p;
}

struct Cleanup {
  ~Cleanup() {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("gp_bond_history_" + std::to_string(getpid())), ec);
  }
} cleanup;

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::string text_of(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream t;
  t << in.rdbuf();
  return t.str();
}

void write_text(const fs::path& p, const std::string& t) {
  std::ofstream out(p);
  out << t;
  REQUIRE(out.good());
}

using ByIds = std::map<std::pair<std::int64_t, std::int64_t>, BondPair>;
ByIds bonds_by_ids(const System& s) {
  ByIds m;
  for (const BondPair& b : s.bonds.pairs()) m[std::minmax(s.particles.id[b.i], s.particles.id[b.j])] = b;
  return m;
}

// A bonded solid in a box off the origin (lo + L - lo is not L in x), whose
// bonds carry a history no length at load could give: r0 away from the
// distance, e_p of both signs (a negative zero among them), activated flags
// on some, one of them with e_p back at exactly 0.
System with_history() {
  System s = test::jiggled_fcc(3, 1.0, 0.05, 1.2, 5);
  const Vec3 shift{3.8, 0.7, -1.3};  // x: hi = lo + L rounds in the next binade
  s.box.lo = shift;
  for (Vec3& x : s.particles.x) x += shift;
  s.sort_spatially();
  std::mt19937_64 g(17);
  std::vector<BondPair> pairs = s.bonds.pairs();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    BondPair& b = pairs[k];
    b.r0 *= 1 + 0.02 * (test::uniform(g) - 0.5);
    switch (k % 4) {
      case 0: b.e_p = 0.0; break;
      case 1:
        b.e_p = 0.01 * (test::uniform(g) - 0.5);
        b.activated = true;
        break;
      case 2: b.e_p = -0.0; break;
      case 3:
        b.e_p = 0.0;
        b.activated = true;
        break;  // moved, and back at 0
    }
  }
  s.bonds = Bonds::from_pairs(s.size(), pairs);
  return s;
}

}  // namespace

TEST_CASE("A data file keeps each bond's r0 e_p and activation flag and each edge to the bit", "[io]") {
  const System s = with_history();
  const fs::path dir = scratch();
  write_lammps_data(s, (dir / "h.data").string());
  DataFileInfo info;
  const System t = read_lammps_data((dir / "h.data").string(), &info);
  CHECK(info.bond_history);
  // the edges, which (lo + L) - lo would not give back here
  CHECK((s.box.lo.x + s.box.lx) - s.box.lo.x != s.box.lx);
  CHECK(same_bits(t.box.lx, s.box.lx));
  CHECK(same_bits(t.box.ly, s.box.ly));
  CHECK(same_bits(t.box.lz, s.box.lz));
  const ByIds a = bonds_by_ids(s), b = bonds_by_ids(t);
  REQUIRE(a.size() == b.size());
  std::size_t moved_back = 0;
  for (const auto& [key, x] : a) {
    INFO(key.first << "-" << key.second);
    const BondPair& y = b.at(key);
    CHECK(same_bits(x.r0, y.r0));
    CHECK(same_bits(x.e_p, y.e_p));  // -0 too
    CHECK(x.activated == y.activated);
    moved_back += x.activated && x.e_p == 0;
  }
  CHECK(moved_back > 0);  // the flag is the file's, not e_p != 0
  CHECK(t.bonds.count_activated() == s.bonds.count_activated());
  // a second round gives the same file, byte for byte
  write_lammps_data(t, (dir / "h2.data").string());
  CHECK(text_of(dir / "h.data") == text_of(dir / "h2.data"));
}

TEST_CASE("A data file without bond comments builds its bonds stress-free at their length at load", "[io]") {
  const fs::path dir = scratch();
  // LAMMPS's own layout: no history; a comment on an axis line that is not an edge is ignored
  write_text(dir / "plain.data",
             "plain\n\n3 atoms\n2 bonds\n1 atom types\n1 bond types\n\n"
             "0 4 xlo xhi # the box of a test\n0 4 ylo yhi\n0 4 zlo zhi\n\n"
             "Atoms # bond\n\n1 1 1 0.5 0.5 0.5\n2 1 1 1.5 0.5 0.5\n3 1 1 0.5 3.75 0.5\n\n"
             "Bonds\n\n1 1 1 2\n2 1 1 3\n");
  DataFileInfo info;
  info.bond_history = true;
  const System s = read_lammps_data((dir / "plain.data").string(), &info);
  CHECK_FALSE(info.bond_history);
  const ByIds b = bonds_by_ids(s);
  CHECK(b.at({1, 2}).r0 == 1.0);
  CHECK(b.at({1, 3}).r0 == 0.75);  // through the periodic face in y
  for (const auto& [key, x] : b) {
    CHECK(x.e_p == 0.0);
    CHECK_FALSE(x.activated);
  }
  SECTION("two fields: activated is e_p != 0") {
    write_text(dir / "two.data",
               "two fields\n\n3 atoms\n2 bonds\n1 atom types\n1 bond types\n\n"
               "0 4 xlo xhi\n0 4 ylo yhi\n0 4 zlo zhi\n\n"
               "Atoms # bond\n\n1 1 1 0.5 0.5 0.5\n2 1 1 1.5 0.5 0.5\n3 1 1 0.5 3.75 0.5\n\n"
               "Bonds\n\n1 1 1 2 # 1.01 0\n2 1 1 3 # 0.8 -0.002\n");
    const ByIds h = bonds_by_ids(read_lammps_data((dir / "two.data").string()));
    CHECK(h.at({1, 2}).r0 == 1.01);
    CHECK_FALSE(h.at({1, 2}).activated);
    CHECK(h.at({1, 3}).e_p == -0.002);
    CHECK(h.at({1, 3}).activated);
  }
}

TEST_CASE("A malformed bond history or edge comment is refused naming the file the line and the field", "[io]") {
  const std::vector<std::string> good = {
      "history corpus",  // 1
      "",
      "3 atoms",
      "2 bonds",
      "1 atom types",  // 5
      "1 bond types",
      "",
      "0 4 xlo xhi # lx 4",
      "0 4 ylo yhi",
      "0 4 zlo zhi",  // 10
      "",
      "Atoms # bond",
      "",
      "1 1 1 0.5 0.5 0.5",
      "2 1 1 1.5 0.5 0.5",  // 15
      "3 1 1 0.5 1.5 0.5",
      "",
      "Bonds",
      "",
      "1 1 1 2 # 1.01 0.002 1",  // 20
      "2 1 1 3 # 0.99 0 0",
  };
  const fs::path dir = scratch();
  auto file = [&](const std::vector<std::string>& lines) {
    std::string t;
    for (const std::string& l : lines) t += l + "\n";
    write_text(dir / "bad.data", t);
    return (dir / "bad.data").string();
  };
  REQUIRE(read_lammps_data(file(good)).bonds.count_activated() == 1);
  struct Case {
    const char* what;
    std::size_t line;
    const char* text;
    const char* says;
  };
  const std::vector<Case> cases = {
      {"r0 not a number", 20, "1 1 1 2 # abc 0 0", "r0 as the comment's first field, got 'abc'"},
      {"r0 zero", 20, "1 1 1 2 # 0 0 0", "positive r0"},
      {"r0 negative", 20, "1 1 1 2 # -1 0 0", "got '-1'"},
      {"r0 not finite", 20, "1 1 1 2 # inf 0 0", "got 'inf'"},
      {"e_p at -1", 21, "2 1 1 3 # 0.99 -1 1", "e_p > -1"},
      {"e_p not a number", 21, "2 1 1 3 # 0.99 nan 1", "second field, got 'nan'"},
      {"e_p so large r_eq overflows", 21, "2 1 1 3 # 1e300 1e300 1", "second field"},
      {"flag not 0 or 1", 20, "1 1 1 2 # 1.01 0.002 2", "activation flag 0 or 1"},
      {"one field", 20, "1 1 1 2 # 1.01", "'# r0 e_p'"},
      {"four fields", 20, "1 1 1 2 # 1.01 0 0 0", "got '# 1.01 0 0 0'"},
      {"words, not a history", 20, "1 1 1 2 # a bond across the grains", "'# r0 e_p'"},
      {"a history on the first line only", 21, "2 1 1 3", "on every Bonds line, as on line 20"},
      {"an edge that is not a number", 8, "0 4 xlo xhi # lx four", "finite positive edge"},
      {"an edge with a second field", 8, "0 4 xlo xhi # lx 4 4", "'# lx L'"},
      {"an edge that is not hi - lo", 8, "0 4 xlo xhi # lx 4.000001", "up to round-off, got 4.000001"},
  };
  for (const Case& c : cases) {
    DYNAMIC_SECTION(c.what) {
      std::vector<std::string> lines = good;
      lines[c.line - 1] = c.text;
      const std::string path = file(lines);
      std::string message;
      try {
        read_lammps_data(path);
      } catch (const DataFileError& e) {
        message = e.what();
      }
      INFO(message);
      CHECK(message.rfind(path + ":" + std::to_string(c.line) + ": expected", 0) == 0);
      CHECK(message.find(c.says) != std::string::npos);
    }
  }
  SECTION("a history on the second line only") {
    std::vector<std::string> lines = good;
    lines[19] = "1 1 1 2";
    const std::string path = file(lines);
    REQUIRE_THROWS_WITH(read_lammps_data(path),
                        Catch::StartsWith(path + ":21: expected no comment on any Bonds line, as on line 20"));
  }
}

TEST_CASE("A data file that cannot be written says why", "[io]") {
  const System s = with_history();
  // /dev/full: every write fails with ENOSPC (io_error_text: "disk full")
  REQUIRE_THROWS_WITH(write_lammps_data(s, "/dev/full"),
                      Catch::StartsWith("/dev/full: writing the data file failed: disk full"));
  const std::string missing = (scratch() / "no_such_dir" / "x.data").string();
  REQUIRE_THROWS_WITH(
      write_lammps_data(s, missing),
      Catch::StartsWith(missing + ": cannot open the data file for writing: No such file or directory"));
}
