// LAMMPS data files and dumps: what goes in comes out to the bit, and every
// malformed file is refused with its name and the line at fault.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/io/lammps_data.hpp"
#include "core/io/lammps_dump.hpp"
#include "core/measure/excess_strain.hpp"
#include "core/system/system.hpp"

namespace {

using gp::Box;
using gp::System;
using gp::Vec3;

// A fresh directory under /tmp for this test's files.
std::string fresh_dir() {
  char tmpl[] = "/tmp/gp_test_lammps_io_XXXXXX";
  REQUIRE(mkdtemp(tmpl) != nullptr);
  return tmpl;
}

std::string g17(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  REQUIRE(out.good());
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

// What a test data file holds, by atom id.
struct Atom {
  std::int64_t id;
  int mol, type;
  Vec3 x, v;
  std::array<int, 3> image;
};

// A perturbed simple cubic lattice of n^3 atoms (spacing 1) in `box`, with
// shuffled non-contiguous ids, two molecules, two types of equal mass and
// random image flags; bonds between all pairs closer than 1.5 (minimum image).
struct Lattice {
  Box box;
  std::vector<Atom> atoms;
  std::vector<std::pair<std::int64_t, std::int64_t>> bonds;

  Lattice(int n, const Box& b, std::uint64_t seed) : box(b) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.05, 0.05), vel(-0.1, 0.1);
    std::uniform_int_distribution<int> img(-2, 2);
    std::vector<std::int64_t> ids;
    for (int k = 0; k < n * n * n; ++k) ids.push_back(100 + 7 * k);
    std::shuffle(ids.begin(), ids.end(), rng);
    int k = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int l = 0; l < n; ++l, ++k) {
          const Vec3 s{(i + 0.5) / n + jitter(rng) / n, (j + 0.5) / n + jitter(rng) / n,
                       (l + 0.5) / n + jitter(rng) / n};
          atoms.push_back({ids[k],
                           1 + k % 2,
                           1 + (k / 3) % 2,
                           box.to_cartesian(s),
                           {vel(rng), vel(rng), vel(rng)},
                           {img(rng), img(rng), img(rng)}});
        }
    for (std::size_t a = 0; a < atoms.size(); ++a)
      for (std::size_t c = a + 1; c < atoms.size(); ++c)
        if (norm(box.minimum_image(atoms[c].x - atoms[a].x)) < 1.5) bonds.emplace_back(atoms[a].id, atoms[c].id);
  }

  std::string data_file(bool velocities = true) const {
    std::ostringstream o;
    o << "test lattice   # title line, always skipped\n\n"
      << atoms.size() << " atoms\n"
      << bonds.size() << " bonds\n2 atom types\n1 bond types\n"
      << "0 angles   # counts we do not use are accepted\n\n";
    o << g17(box.lo.x) << " " << g17(box.lo.x + box.lx) << " xlo xhi\n";
    o << g17(box.lo.y) << " " << g17(box.lo.y + box.ly) << " ylo yhi\n";
    o << g17(box.lo.z) << " " << g17(box.lo.z + box.lz) << " zlo zhi\n";
    if (!box.orthogonal()) o << g17(box.xy) << " " << g17(box.xz) << " " << g17(box.yz) << " xy xz yz\n";
    o << "\nMasses\n\n1 1.0\n2 1.0  # same mass, as the model needs\n\nAtoms # bond\n\n";
    for (const Atom& a : atoms)
      o << a.id << " " << a.mol << " " << a.type << " " << g17(a.x.x) << " " << g17(a.x.y) << " " << g17(a.x.z) << " "
        << a.image[0] << " " << a.image[1] << " " << a.image[2] << "\n";
    if (velocities) {
      o << "\nVelocities\n\n";
      for (const Atom& a : atoms) o << a.id << " " << g17(a.v.x) << " " << g17(a.v.y) << " " << g17(a.v.z) << "\n";
    }
    o << "\nBonds\n\n";
    int b = 0;
    for (const auto& [i, j] : bonds) o << ++b << " 1 " << i << " " << j << "\n";
    return o.str();
  }
};

std::map<std::int64_t, std::size_t> index_of(const System& s) {
  std::map<std::int64_t, std::size_t> m;
  for (std::size_t i = 0; i < s.size(); ++i) m[s.particles.id[i]] = i;
  return m;
}

// Bonds as (smaller id, larger id) -> r0.
std::map<std::pair<std::int64_t, std::int64_t>, double> bonds_by_id(const System& s) {
  std::map<std::pair<std::int64_t, std::int64_t>, double> m;
  for (const gp::BondPair& b : s.bonds.pairs()) m[std::minmax(s.particles.id[b.i], s.particles.id[b.j])] = b.r0;
  return m;
}

// Bitwise equality of two doubles (== would call -0 and 0 equal).
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a.x, b.x) && same_bits(a.y, b.y) && same_bits(a.z, b.z);
}

void require_same_box(const Box& a, const Box& b) {
  REQUIRE(same_bits(a.lo, b.lo));
  REQUIRE(same_bits(a.lx, b.lx));
  REQUIRE(same_bits(a.ly, b.ly));
  REQUIRE(same_bits(a.lz, b.lz));
  REQUIRE(same_bits(a.xy, b.xy));
  REQUIRE(same_bits(a.xz, b.xz));
  REQUIRE(same_bits(a.yz, b.yz));
}

// Two systems hold the same particles (matched by id) and bonds, to the bit.
void require_same_system(const System& a, const System& b) {
  require_same_box(a.box, b.box);
  REQUIRE(a.size() == b.size());
  REQUIRE(a.model.mass == b.model.mass);
  const auto ib = index_of(b);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto it = ib.find(a.particles.id[i]);
    REQUIRE(it != ib.end());
    const std::size_t j = it->second;
    REQUIRE(a.particles.type[i] == b.particles.type[j]);
    REQUIRE(a.particles.grain[i] == b.particles.grain[j]);
    REQUIRE(a.particles.image[i] == b.particles.image[j]);
    REQUIRE(same_bits(a.particles.x[i], b.particles.x[j]));
    REQUIRE(same_bits(a.particles.v[i], b.particles.v[j]));
  }
  const auto ba = bonds_by_id(a), bb = bonds_by_id(b);
  REQUIRE(ba.size() == bb.size());
  for (const auto& [key, r0] : ba) {
    const auto it = bb.find(key);
    REQUIRE(it != bb.end());
    REQUIRE(same_bits(r0, it->second));
  }
}

// One parsed dump frame.
struct DumpFrame {
  std::int64_t step = -1;
  std::size_t n = 0;
  std::string bounds_item;
  std::vector<std::vector<double>> bounds;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
};

DumpFrame read_dump(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  DumpFrame f;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("ITEM: TIMESTEP", 0) == 0) {  // then "# grainpress <version>"
      std::getline(in, line);
      f.step = std::stoll(line);
    } else if (line == "ITEM: NUMBER OF ATOMS") {
      std::getline(in, line);
      f.n = std::stoull(line);
    } else if (line.rfind("ITEM: BOX BOUNDS", 0) == 0) {
      f.bounds_item = line;
      for (int k = 0; k < 3; ++k) {
        std::getline(in, line);
        std::istringstream w(line);
        std::vector<double> v;
        for (std::string t; w >> t;) v.push_back(std::strtod(t.c_str(), nullptr));
        f.bounds.push_back(v);
      }
    } else if (line.rfind("ITEM: ATOMS", 0) == 0) {
      std::istringstream w(line.substr(12));
      for (std::string t; w >> t;) f.columns.push_back(t);
      while (std::getline(in, line)) {
        std::istringstream r(line);
        std::vector<std::string> row;
        for (std::string t; r >> t;) row.push_back(t);
        f.rows.push_back(row);
      }
    }
  }
  return f;
}

}  // namespace

TEST_CASE("A data file read - written and read again gives the same system to the bit", "[io]") {
  const std::string dir = fresh_dir();
  // lo off zero, so xhi - xlo rounds: the writer must still give back lx exactly.
  const Box box{{-1.3, 0.3, -2.7}, 3.9, 3.9, 4.3};  // 0.3 + 3.9 - 0.3 != 3.9 in doubles
  const Lattice lat(4, box, 11);
  write_text(dir + "/in.data", lat.data_file());

  System s = gp::read_lammps_data(dir + "/in.data");
  SECTION("the first load holds what the file says, in file order") {
    REQUIRE(s.size() == lat.atoms.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Atom& a = lat.atoms[i];
      REQUIRE(s.particles.id[i] == a.id);
      REQUIRE(s.particles.grain[i] == a.mol);
      REQUIRE(s.particles.type[i] == a.type);
      REQUIRE(s.particles.image[i] == a.image);
      REQUIRE(same_bits(s.particles.x[i], a.x));  // %.17g reads back to the same bits
      REQUIRE(same_bits(s.particles.v[i], a.v));
    }
    REQUIRE(s.box.lo == box.lo);
    // lx = xhi - xlo: within one rounding of the printed sum (round-off, 2 ulp of the edge).
    REQUIRE(std::abs(s.box.lx - box.lx) <= 4e-16 * box.lx * 2);
    REQUIRE(s.bonds.count() == lat.bonds.size());
    // Each r0 is the brute-force shortest periodic distance (27 images; the lattice is orthogonal).
    const auto idx = index_of(s);
    for (const auto& [key, r0] : bonds_by_id(s)) {
      const Vec3 d = s.particles.x[idx.at(key.second)] - s.particles.x[idx.at(key.first)];
      double best = INFINITY;
      for (int i = -1; i <= 1; ++i)
        for (int j = -1; j <= 1; ++j)
          for (int k = -1; k <= 1; ++k)
            best = std::min(best, norm(d + s.box.h_times({double(i), double(j), double(k)})));
      REQUIRE(r0 == Approx(best).epsilon(1e-14));  // round-off of the image shift, a few ulp
      REQUIRE(r0 < 1.5);
    }
    REQUIRE(s.bonds.count_activated() == 0);
  }
  SECTION("written as a data file (after spatial reordering) and read again, nothing changes") {
    s.sort_spatially();  // the writer must sort by id again
    gp::write_lammps_data(s, dir + "/out.data");
    const System t = gp::read_lammps_data(dir + "/out.data");
    require_same_system(s, t);
    // Atoms come out sorted by id.
    for (std::size_t i = 1; i < t.size(); ++i) REQUIRE(t.particles.id[i - 1] < t.particles.id[i]);
    // And once more: the second written file is the first, byte for byte.
    gp::write_lammps_data(t, dir + "/out2.data");
    std::ifstream f1(dir + "/out.data"), f2(dir + "/out2.data");
    std::stringstream b1, b2;
    b1 << f1.rdbuf();
    b2 << f2.rdbuf();
    REQUIRE(b1.str() == b2.str());
  }
  SECTION("written as a dump, ids, types, molecules, positions, images and velocities are kept") {
    s.sort_spatially();
    for (std::size_t i = 0; i < s.size(); ++i) s.particles.f[i] = {0.25 * double(i), -1.0 / 3.0, 1e-300};
    const std::vector<double> excess = gp::per_particle_excess_strain(s);
    gp::write_lammps_dump(s, dir + "/out.dump");
    const DumpFrame f = read_dump(dir + "/out.dump");
    REQUIRE(f.step == 0);
    REQUIRE(f.n == s.size());
    REQUIRE(f.bounds_item == "ITEM: BOX BOUNDS pp pp pp");
    REQUIRE(f.columns == std::vector<std::string>{"id", "type", "mol", "x", "y", "z", "ix", "iy", "iz", "vx", "vy",
                                                  "vz", "fx", "fy", "fz", "excess"});
    REQUIRE(f.rows.size() == s.size());
    const auto idx = index_of(s);
    std::int64_t last = 0;
    for (const auto& r : f.rows) {
      REQUIRE(r.size() == 16);
      const std::int64_t id = std::stoll(r[0]);
      REQUIRE(id > last);  // sorted by id
      last = id;
      const std::size_t i = idx.at(id);
      REQUIRE(std::stoi(r[1]) == s.particles.type[i]);
      REQUIRE(std::stoi(r[2]) == s.particles.grain[i]);
      // The lattice is inside the box, so wrapping leaves every bit.
      for (int k = 0; k < 3; ++k) {
        REQUIRE(same_bits(std::strtod(r[3 + k].c_str(), nullptr), s.particles.x[i][k]));
        REQUIRE(std::stoi(r[6 + k]) == s.particles.image[i][k]);
        REQUIRE(same_bits(std::strtod(r[9 + k].c_str(), nullptr), s.particles.v[i][k]));
        REQUIRE(same_bits(std::strtod(r[12 + k].c_str(), nullptr), s.particles.f[i][k]));
      }
      REQUIRE(same_bits(std::strtod(r[15].c_str(), nullptr), excess[i]));
    }
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("A triclinic box survives the data file and its dump bounds are LAMMPS's bounding box", "[io]") {
  const std::string dir = fresh_dir();
  const Box box{{0.1, 0.7, 0.3}, 4.1, 3.9, 4.3, 0.7, -0.4, 0.35};
  const Lattice lat(4, box, 5);
  write_text(dir + "/tri.data", lat.data_file());
  System s = gp::read_lammps_data(dir + "/tri.data");
  REQUIRE_FALSE(s.box.orthogonal());
  REQUIRE(s.box.xy == 0.7);
  REQUIRE(s.box.xz == -0.4);
  REQUIRE(s.box.yz == 0.35);
  // r0 through the tilted minimum image equals the brute-force shortest image.
  const auto idx = index_of(s);
  for (const auto& [key, r0] : bonds_by_id(s)) {
    const Vec3 d = s.particles.x[idx.at(key.second)] - s.particles.x[idx.at(key.first)];
    double best = INFINITY;
    for (int i = -2; i <= 2; ++i)
      for (int j = -2; j <= 2; ++j)
        for (int k = -2; k <= 2; ++k) best = std::min(best, norm(d + s.box.h_times({double(i), double(j), double(k)})));
    REQUIRE(r0 == Approx(best).epsilon(1e-14));  // round-off of the image shift
  }
  gp::write_lammps_data(s, dir + "/tri_out.data");
  const System t = gp::read_lammps_data(dir + "/tri_out.data");
  require_same_system(s, t);

  gp::write_lammps_dump(s, dir + "/tri.dump");
  const DumpFrame f = read_dump(dir + "/tri.dump");
  REQUIRE(f.bounds_item == "ITEM: BOX BOUNDS xy xz yz pp pp pp");
  // xlo_bound = xlo + min(0, xy, xz, xy + xz), xhi_bound = xhi + max(...), y likewise with yz.
  REQUIRE(f.bounds[0][0] == Approx(0.1 - 0.4).margin(1e-15));
  REQUIRE(f.bounds[0][1] == Approx(0.1 + 4.1 + 0.7).margin(1e-15));
  REQUIRE(f.bounds[0][2] == 0.7);
  REQUIRE(f.bounds[1][0] == Approx(0.7).margin(1e-15));
  REQUIRE(f.bounds[1][1] == Approx(0.7 + 3.9 + 0.35).margin(1e-15));
  REQUIRE(f.bounds[1][2] == -0.4);
  REQUIRE(f.bounds[2][0] == 0.3);
  REQUIRE(f.bounds[2][1] == Approx(0.3 + 4.3).margin(1e-15));
  REQUIRE(f.bounds[2][2] == 0.35);
  std::filesystem::remove_all(dir);
}

TEST_CASE("A dump wraps positions into the cell and keeps the unwrapped position in its image flags", "[io]") {
  const std::string dir = fresh_dir();
  const Box box{{0, 0, 0}, 5, 5, 5, 1.0, 0.5, -1.5};
  write_text(dir + "/out.data",
             "two atoms outside the cell\n\n2 atoms\n1 atom types\n"
             "0 5 xlo xhi\n0 5 ylo yhi\n0 5 zlo zhi\n1 0.5 -1.5 xy xz yz\n\n"
             "Atoms # molecular\n\n1 3 1 -0.7 2.0 6.1 0 1 0\n2 3 1 12.25 -3.5 -0.2 -1 0 2\n");
  const System s = gp::read_lammps_data(dir + "/out.data");
  require_same_box(s.box, box);
  gp::write_lammps_dump(s, dir + "/out.dump");
  const DumpFrame f = read_dump(dir + "/out.dump");
  REQUIRE(f.rows.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& r = f.rows[i];
    const Vec3 x{std::strtod(r[3].c_str(), nullptr), std::strtod(r[4].c_str(), nullptr),
                 std::strtod(r[5].c_str(), nullptr)};
    const std::array<int, 3> im{std::stoi(r[6]), std::stoi(r[7]), std::stoi(r[8])};
    const Vec3 u = box.to_fractional(x);
    for (int k = 0; k < 3; ++k) {
      REQUIRE(u[k] >= 0.0);
      REQUIRE(u[k] < 1.0);
    }
    const Vec3 a = box.unwrap(x, im), b = box.unwrap(s.particles.x[i], s.particles.image[i]);
    // Shifting by whole periods and back: round-off of a few ulp of the coordinates (~10 d).
    for (int k = 0; k < 3; ++k) REQUIRE(a[k] == Approx(b[k]).margin(1e-14));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("A bpm/sphere data file sets the particle mass from density and diameter", "[io]") {
  // Hand-written in the layout of LAMMPS's write_data for atom_style bpm/sphere,
  // with sections this model does not use (Pair Coeffs, Angles, Angle Coeffs).
  const std::string path = std::string(GP_TEST_DIR) + "/data/bpm_sphere.data";
  const System s = gp::read_lammps_data(path);
  REQUIRE(s.size() == 4);
  // m = rho pi d^3 / 6 with d = 1.2, rho = 0.75: round-off of three products.
  REQUIRE(s.model.mass == Approx(0.75 * std::numbers::pi / 6.0 * 1.2 * 1.2 * 1.2).epsilon(1e-15));
  REQUIRE(s.model.d == 1.2);
  REQUIRE(s.particles.id == std::vector<std::int64_t>{4, 2, 3, 1});
  REQUIRE(s.particles.grain == std::vector<std::int32_t>{2, 1, 2, 1});
  REQUIRE(s.particles.x[0] == Vec3{1.2, 1.2, 0.5});
  REQUIRE(s.particles.image[0] == std::array<int, 3>{0, 1, -1});
  REQUIRE(s.particles.v[1] == Vec3{0.01, -0.02, 0.03});  // angular velocities ignored
  REQUIRE(s.bonds.count() == 2);
  const auto b = bonds_by_id(s);
  REQUIRE(b.at({1, 2}) == Approx(1.2).epsilon(1e-15));  // 1.7 - 0.5 along x
  // Atoms 3 and 4 are 1.2 apart through the periodic boundary in z (0.5 and 5.3, lz = 6).
  REQUIRE(b.at({3, 4}) == Approx(1.2).epsilon(1e-14));

  SECTION("the same file without the style comment is read the same (8 columns: bpm/sphere)") {
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    std::string t = text.str();
    const auto at = t.find("Atoms # bpm/sphere");
    REQUIRE(at != std::string::npos);
    t.replace(at, std::strlen("Atoms # bpm/sphere"), "Atoms");
    const std::string dir = fresh_dir();
    write_text(dir + "/nostyle.data", t);
    const System u = gp::read_lammps_data(dir + "/nostyle.data");
    require_same_system(s, u);
    REQUIRE(u.model.d == s.model.d);
    std::filesystem::remove_all(dir);
  }
}

TEST_CASE("Every kind of malformed data file is refused naming the file and the line at fault", "[io]") {
  // A small valid file; each case breaks one thing and says which line is at fault.
  const std::vector<std::string> good = {
      "malformed-file corpus",  // 1
      "",
      "4 atoms",
      "3 bonds",
      "2 atom types",  // 5
      "1 bond types",
      "",
      "0 4 xlo xhi",
      "0 4 ylo yhi",
      "0 4 zlo zhi",  // 10
      "",
      "Masses",
      "",
      "1 1.0",
      "2 1.0",  // 15
      "",
      "Atoms # bond",
      "",
      "1 1 1 0.5 0.5 0.5 0 0 0",
      "2 1 2 1.5 0.5 0.5 0 0 0",  // 20
      "3 2 1 0.5 1.5 0.5 0 0 0",
      "4 2 2 1.5 1.5 0.5",
      "",
      "Velocities",
      "",  // 25
      "1 0 0 0",
      "2 0 0 0",
      "3 0 0 0",
      "4 0 0 0",
      "",  // 30
      "Bonds",
      "",
      "1 1 1 2",
      "2 1 3 4",
      "3 1 1 3",  // 35
  };
  const std::string dir = fresh_dir();
  // The valid file itself loads.
  write_text(dir + "/good.data", join_lines(good));
  REQUIRE(gp::read_lammps_data(dir + "/good.data").bonds.count() == 3);

  struct Case {
    const char* what;
    std::function<std::size_t(std::vector<std::string>&)> breakit;  // returns the 1-based line at fault
    const char* says;                                               // part of the message
  };
  auto set = [](std::size_t line, std::string text) {
    return [line, text](std::vector<std::string>& l) {
      l[line - 1] = text;
      return line;
    };
  };
  const std::vector<Case> cases = {
      {"no atoms count",
       [](auto& l) {
         l.erase(l.begin() + 2);
         return std::size_t(16);
       },
       "'N atoms'"},
      {"no box edge",
       [](auto& l) {
         l.erase(l.begin() + 8);
         return std::size_t(1);
       },
       "'ylo yhi'"},
      {"header count not a number", set(4, "three bonds"), "'three'"},
      {"box with hi <= lo", set(9, "2 2 ylo yhi"), "yhi > ylo"},
      {"wrong column count", set(20, "2 1 2 1.5 0.5"), "got 5"},
      {"non-numeric coordinate", set(21, "3 2 1 0.5 abc 0.5 0 0 0"), "'abc'"},
      {"non-finite coordinate", set(21, "3 2 1 0.5 nan 0.5 0 0 0"), "'nan'"},
      {"fractional image flag", set(19, "1 1 1 0.5 0.5 0.5 0 0.5 0"), "image flag"},
      {"duplicate atom id", set(21, "2 2 1 0.5 1.5 0.5 0 0 0"), "line 20"},
      {"atom type beyond the header's", set(20, "2 1 3 1.5 0.5 0.5 0 0 0"), "[1, 2]"},
      {"fewer atoms than declared",
       [](auto& l) {
         l[2] = "5 atoms";
         return std::size_t(23);
       },
       "got 4 before"},
      {"more atoms than declared",
       [](auto& l) {
         l[2] = "3 atoms";
         return std::size_t(22);
       },
       "end after 3"},
      {"bond naming a missing atom", set(34, "2 1 3 9"), "id 9"},
      {"bond of an atom to itself", set(34, "2 1 3 3"), "two different atoms"},
      {"the same pair bonded twice", set(35, "3 1 2 1"), "line 33"},
      {"bond type beyond the header's", set(33, "1 2 1 2"), "bond type"},
      {"bonds section shorter than declared",
       [](auto& l) {
         l.pop_back();
         return std::size_t(35);
       },
       "end of the file"},
      {"different masses in use", set(15, "2 2.0"), "same mass"},
      {"velocity of a missing atom", set(27, "7 0 0 0"), "got 7"},
      {"velocity with too few columns", set(28, "3 0 0"), "got 3"},
      {"unknown section", set(31, "Bondz"), "'Bondz'"},
      {"unknown atom style", set(17, "Atoms # ellipsoid"), "'ellipsoid'"},
      {"tilt beyond half an edge",
       [](auto& l) {
         l.insert(l.begin() + 10, "2.5 0 0 xy xz yz");
         return std::size_t(11);
       },
       "|xy|"},
      {"unrecognisable column count without a style",
       [](auto& l) {
         l[16] = "Atoms";
         for (int k = 18; k <= 21; ++k) l[k] += " 0 0 0";
         l[21] += " 0 0 0";
         return std::size_t(19);
       },
       "got 12"},
      {"a second atoms count",
       [](auto& l) {
         l.insert(l.begin() + 3, "4 atoms");
         return std::size_t(4);
       },
       "line 3"},
  };
  for (const Case& c : cases) {
    DYNAMIC_SECTION(c.what) {
      std::vector<std::string> lines = good;
      const std::size_t line = c.breakit(lines);
      const std::string path = dir + "/bad.data";
      write_text(path, join_lines(lines));
      std::string message;
      try {
        gp::read_lammps_data(path);
      } catch (const gp::DataFileError& e) {
        message = e.what();
      }
      INFO(message);
      REQUIRE(message.rfind(path + ":" + std::to_string(line) + ": expected", 0) == 0);
      REQUIRE(message.find(c.says) != std::string::npos);
    }
  }
  SECTION("an empty file and a missing file") {
    write_text(dir + "/empty.data", "");
    REQUIRE_THROWS_WITH(gp::read_lammps_data(dir + "/empty.data"), Catch::StartsWith(dir + "/empty.data:1: expected"));
    REQUIRE_THROWS_AS(gp::read_lammps_data(dir + "/none.data"), gp::DataFileError);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("A system built in memory is written and read back to the bit when its box starts at 0 or -L/2", "[io]") {
  System s;
  s.particles.add(5, {0.5, 1.0, -1.0}, 1, 1);
  s.particles.add(2, {1.5, 1.0, -1.0}, 1, 1);
  s.particles.add(9, {1.6, 1.8, 1.8}, 2, 1);  // bonded to 5 through a periodic boundary
  s.particles.v[2] = {-0.0, 1e-310, 3.0};     // a negative zero and a subnormal must survive too
  const std::string dir = fresh_dir();
  auto round_trip = [&](const Box& box) {
    s.box = box;
    const Vec3 d = s.box.minimum_image(s.particles.x[2] - s.particles.x[0]);
    s.bonds = gp::Bonds::from_pairs(3, {{0, 1, 1.0}, {0, 2, norm(d)}});  // r0 as the reader computes it
    gp::write_lammps_data(s, dir + "/mem.data");
    return gp::read_lammps_data(dir + "/mem.data");
  };
  SECTION("lo = -L/2: hi = L/2 and hi - lo = L exactly") {
    const System t = round_trip(Box{{-1.95, -1.95, -1.95}, 3.9, 3.9, 3.9, 0.3, -0.2, 0.1});
    require_same_system(s, t);
    REQUIRE(std::signbit(t.particles.v[index_of(t).at(9)].x));
  }
  SECTION("lo = 0") {
    const System t = round_trip(Box{{0, 0, 0}, 3.9, 3.7, 4.3});
    require_same_system(s, t);
  }
  SECTION("any other lo: the edge from its axis line's comment") {
    // 0.3 + 3.9 - 0.3 != 3.9 in doubles: the bounds alone cannot hold 3.9
    // exactly, the "# lx L" comment does
    const Box box{{0.3, 0.7, -1.3}, 3.9, 3.9, 3.9};
    REQUIRE((0.3 + 3.9) - 0.3 != 3.9);
    const System t = round_trip(box);
    require_same_system(s, t);
  }
  std::filesystem::remove_all(dir);
}
