// Issue 23: checkpoints as standard H5MD (rows by id, positions relative to
// the box origin, shared step and time, author, creator version) that still
// restore the System exactly and in its memory order; format-1 files still
// read; `grainpress --version`; `grainpress export` as a LAMMPS data file.
// The standard readers themselves (h5py, MDAnalysis, ASE) are checked on the
// binary's files by tests/python/test_standard_readers.py.
#include <hdf5.h>
#include <pwd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "campaign/checkpoint/checkpoint.hpp"
#include "core/backend/backend.hpp"
#include "core/effects/bond_plastic.hpp"
#include "core/io/lammps_data.hpp"
#include "core/io/lammps_dump.hpp"
#include "core/version.hpp"
#include "scenes.hpp"

namespace fs = std::filesystem;
using namespace gp;
using namespace gp::checkpoint;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("gp_h5md_test_" + std::to_string(getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

struct Cleanup {
  ~Cleanup() {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("gp_h5md_test_" + std::to_string(getpid())), ec);
  }
} cleanup;

// A bonded, jiggled solid in a box whose origin is off 0 (lo = -0.3 L - 0.0123
// per axis, so x - lo is inexact for most particles), spatially sorted (memory
// order is not id order), run a few compacting steps so bonds carry strain.
System scene() {
  System s = test::jiggled_fcc(3, 1.0, 0.1, 1.2, 7);
  const Vec3 shift{-0.3 * s.box.lx - 0.0123, -0.3 * s.box.ly - 0.0123, -0.3 * s.box.lz - 0.0123};
  s.box.lo = shift;
  for (Vec3& x : s.particles.x) x += shift;
  test::random_velocities(s, 0.02, 11);
  s.effects = Effects::paper();
  s.model.eps_p = 0.005;
  s.sort_spatially();
  Integrator integ;
  integ.dt = 0.1;
  integ.deformation.reference = s.box;
  integ.deformation.compaction = StrainSchedule::constant(5e-3);
  integ.setup(s);
  integ.run(s, 30);
  return s;
}

template <class T>
std::vector<T> read_dataset(hid_t f, const char* name, hid_t type, std::size_t count) {
  std::vector<T> v(count);
  const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  REQUIRE(d >= 0);
  REQUIRE(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
  H5Dclose(d);
  return v;
}

std::string read_string_attr(hid_t f, const char* object, const char* name) {
  const hid_t a = H5Aopen_by_name(f, object, name, H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(a >= 0);
  const hid_t t = H5Aget_type(a);
  std::string buf(H5Tget_size(t), '\0');
  REQUIRE(H5Aread(a, t, buf.data()) >= 0);
  H5Tclose(t);
  H5Aclose(a);
  buf.resize(std::strlen(buf.c_str()));
  return buf;
}

bool same_bits(const Vec3& a, const Vec3& b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Runs a shell command; returns its stdout, sets the exit status.
std::string run(const std::string& cmd, int& status) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p);
  char buf[4096];
  for (std::size_t k; (k = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, k);
  const int rc = pclose(p);
  status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

}  // namespace

TEST_CASE("A checkpoint's H5MD rows are in id order - with positions relative to the box origin",
          "[checkpoint][h5md]") {
  const System s = scene();
  const std::size_t n = s.size();
  bool reordered = false;
  for (std::size_t i = 0; i < n; ++i) reordered |= s.particles.id[i] != std::int64_t(i + 1);
  REQUIRE(reordered);  // memory order is not id order, else the test proves nothing
  const fs::path file = scratch("rows") / "c.h5";
  write_checkpoint(file, s, {});
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const auto ids = read_dataset<std::int64_t>(f, "/particles/all/id", H5T_NATIVE_INT64, n);
  const auto pos = read_dataset<double>(f, "/particles/all/position/value", H5T_NATIVE_DOUBLE, 3 * n);
  const auto vel = read_dataset<double>(f, "/particles/all/velocity/value", H5T_NATIVE_DOUBLE, 3 * n);
  const auto img = read_dataset<std::int32_t>(f, "/particles/all/image/value", H5T_NATIVE_INT32, 3 * n);
  H5Fclose(f);
  CHECK(std::is_sorted(ids.begin(), ids.end()));
  CHECK(std::adjacent_find(ids.begin(), ids.end()) == ids.end());
  std::map<std::int64_t, std::size_t> row;
  for (std::size_t r = 0; r < n; ++r) row[ids[r]] = r;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t r = row.at(s.particles.id[i]);
    const Vec3 rel = s.particles.x[i] - s.box.lo;
    CHECK(same_bits(rel, {pos[3 * r], pos[3 * r + 1], pos[3 * r + 2]}));
    CHECK(same_bits(s.particles.v[i], {vel[3 * r], vel[3 * r + 1], vel[3 * r + 2]}));
    for (int c = 0; c < 3; ++c) CHECK(img[3 * r + c] == s.particles.image[i][c]);
  }
}

TEST_CASE("A checkpoint restores positions and memory order exactly where x - lo + lo is not x", "[checkpoint][h5md]") {
  const System s = scene();
  std::size_t inexact = 0;
  for (const Vec3& x : s.particles.x) inexact += !same_bits((x - s.box.lo) + s.box.lo, x);
  REQUIRE(inexact > 0);  // the positions could not come back from the H5MD view
  const fs::path file = scratch("exact") / "c.h5";
  write_checkpoint(file, s, {});
  const System r = read_checkpoint(file).system;
  REQUIRE(r.size() == s.size());
  CHECK(std::memcmp(r.particles.x.data(), s.particles.x.data(), s.size() * sizeof(Vec3)) == 0);
  CHECK(r.particles.id == s.particles.id);
  CHECK(std::memcmp(r.particles.v.data(), s.particles.v.data(), s.size() * sizeof(Vec3)) == 0);
  CHECK(std::memcmp(r.particles.f.data(), s.particles.f.data(), s.size() * sizeof(Vec3)) == 0);
  CHECK(r.particles.image == s.particles.image);
  CHECK(r.particles.type == s.particles.type);
  CHECK(r.particles.grain == s.particles.grain);
  CHECK(r.bonds.partner == s.bonds.partner);
}

TEST_CASE("Every H5MD element's step and time are hard links to position's", "[checkpoint][h5md]") {
  const fs::path file = scratch("links") / "c.h5";
  write_checkpoint(file, scene(), {});
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  auto token = [&](const std::string& name) {
    H5O_info_t info;  // HDF5 1.10: the object's address identifies it
    REQUIRE(H5Oget_info_by_name2(f, name.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) >= 0);
    return std::make_pair(info.addr, info.rc);
  };
  for (const char* t : {"step", "time"}) {
    const auto [pos, links] = token(std::string("/particles/all/position/") + t);
    CHECK(links == 5);  // position, velocity, force, image, box/edges
    for (const char* e : {"velocity", "force", "image", "box/edges"}) {
      INFO(e << "/" << t);
      const auto [other, _] = token(std::string("/particles/all/") + e + "/" + t);
      CHECK(other == pos);
    }
  }
  H5Fclose(f);
}

TEST_CASE("The H5MD author is the passwd entry's name when USER is unset", "[checkpoint][h5md]") {
  const char* was = std::getenv("USER");
  const std::string saved = was ? was : "";
  const passwd* pw = getpwuid(geteuid());
  REQUIRE(pw);
  const std::string expected = pw->pw_name;
  unsetenv("USER");
  const fs::path file = scratch("author") / "c.h5";
  write_checkpoint(file, scene(), {});
  if (was) setenv("USER", saved.c_str(), 1);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  CHECK(read_string_attr(f, "/h5md/author", "name") == expected);
  CHECK(read_string_attr(f, "/h5md/creator", "version") == version_string());
  H5Fclose(f);
}

TEST_CASE("A format-1 checkpoint still reads - in the memory order it was written in", "[checkpoint][h5md]") {
  // tests/data/checkpoint_format1.h5: written by the format-1 writer (a step
  // 100 checkpoint of a 79-particle bulk compaction), rows in memory order,
  // positions with the origin included
  const fs::path file = fs::path(GP_TEST_DIR) / "data" / "checkpoint_format1.h5";
  const System s = read_checkpoint(file).system;
  REQUIRE(s.size() == 79);
  CHECK(s.step == 100);
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const auto ids = read_dataset<std::int64_t>(f, "/particles/all/id", H5T_NATIVE_INT64, 79);
  const auto pos = read_dataset<double>(f, "/particles/all/position/value", H5T_NATIVE_DOUBLE, 3 * 79);
  H5Fclose(f);
  CHECK(s.particles.id == ids);
  CHECK(std::memcmp(s.particles.x.data(), pos.data(), pos.size() * sizeof(double)) == 0);
}

TEST_CASE("grainpress --version prints the version the files carry", "[cli][h5md]") {
  int status = -1;
  const std::string out = run(std::string(GP_BINARY) + " --version", status);
  CHECK(status == 0);
  CHECK(out == "grainpress " + version_string() + "\n");
  CHECK(version_string().find("(git ") != std::string::npos);
  std::ostringstream dump;
  write_lammps_dump(scene(), dump);
  CHECK(dump.str().rfind("ITEM: TIMESTEP # grainpress " + version_string() + "\n", 0) == 0);
}

TEST_CASE("An exported data file holds the checkpoint's particles and bonds and their r0 and e_p exactly",
          "[cli][export][h5md]") {
  const System s = scene();
  const fs::path dir = scratch("export");
  const fs::path ck = dir / "c.h5", data = dir / "c.data";
  write_checkpoint(ck, s, {});
  int status = -1;
  run(std::string(GP_BINARY) + " export --checkpoint " + ck.string() + " --out " + data.string() + " >/dev/null",
      status);
  REQUIRE(status == 0);
  DataFileInfo info;
  const System d = read_lammps_data(data.string(), &info);
  CHECK(info.bond_history);
  REQUIRE(d.size() == s.size());
  std::map<std::int64_t, std::size_t> at;  // id -> index in d (the file's order, by id)
  for (std::size_t k = 0; k < d.size(); ++k) at[d.particles.id[k]] = k;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const std::size_t k = at.at(s.particles.id[i]);
    CHECK(same_bits(d.particles.x[k], s.particles.x[i]));  // %.17g reads back to the bits
    CHECK(same_bits(d.particles.v[k], s.particles.v[i]));
    CHECK(d.particles.image[k] == s.particles.image[i]);
    CHECK(d.particles.type[k] == s.particles.type[i]);
    CHECK(d.particles.grain[k] == s.particles.grain[i]);
  }
  // the box, edges included (each axis line's "# lx L")
  CHECK(same_bits(d.box.lo, s.box.lo));
  CHECK(same_bits({d.box.lx, d.box.ly, d.box.lz}, {s.box.lx, s.box.ly, s.box.lz}));
  CHECK(same_bits({d.box.xy, d.box.xz, d.box.yz}, {s.box.xy, s.box.xz, s.box.yz}));
  // the same bonds by id pair, each with its own r0, e_p and activation flag
  std::map<std::pair<std::int64_t, std::int64_t>, BondPair> bonds;
  for (const BondPair& b : s.bonds.pairs()) bonds[std::minmax(s.particles.id[b.i], s.particles.id[b.j])] = b;
  const std::vector<BondPair> loaded = d.bonds.pairs();
  REQUIRE(loaded.size() == bonds.size());
  for (const BondPair& b : loaded) {
    const auto it = bonds.find(std::minmax(d.particles.id[b.i], d.particles.id[b.j]));
    REQUIRE(it != bonds.end());
    CHECK(std::memcmp(&b.r0, &it->second.r0, 8) == 0);
    CHECK(std::memcmp(&b.e_p, &it->second.e_p, 8) == 0);
    CHECK(b.activated == it->second.activated);
  }
}

TEST_CASE("grainpress md on an export of a yielded checkpoint has its forces and continues it bit for bit",
          "[cli][export][h5md]") {
  const System s = scene();
  // the test means something only if the bonds carry a history: yielded
  // (e_p != 0) and stretched off their rest length, so that bonds rebuilt
  // stress-free at their length at load would give other forces
  REQUIRE(s.bonds.count_activated() > 0);
  double strain = 0;
  for (const BondPair& b : s.bonds.pairs()) {
    const double r = norm(s.box.minimum_image(s.particles.x[b.j] - s.particles.x[b.i]));
    strain = std::max(strain, std::abs(r / BondPlastic::r_eq(b.r0, b.e_p) - 1));
  }
  REQUIRE(strain > 1e-3);
  const fs::path dir = scratch("continue");
  const fs::path ck = dir / "c.h5", data = dir / "c.data";
  write_checkpoint(ck, s, {});
  int status = -1;
  run(std::string(GP_BINARY) + " export --checkpoint " + ck.string() + " --out " + data.string() + " >/dev/null",
      status);
  REQUIRE(status == 0);

  // md's model: the paper's effects, --eps-p as the scene's, --dt 0.1 and
  // the default cap and skin, which are the scene's too; --rate compacts
  // at the scene's rate, so bonds go on yielding
  const std::string md = std::string(GP_BINARY) + " md --data " + data.string() + " --eps-p 0.005 --dt 0.1 --rate 5e-3";
  // The checkpoint continued by the path md runs (campaign/cli/md.cpp):
  // paper effects, eps_p, sort_spatially, compaction from the current box
  // and time, setup, forces, run. md's clock starts at step 0, time 0 (a data
  // file has neither), and so does this one: the box at time t is computed
  // from t - t_reference, which is not bit for bit the same from 3.0 as
  // from 0.
  auto from_checkpoint = [&](std::int64_t steps) {
    System c = read_checkpoint(ck).system;
    c.step = 0;
    c.time = 0;
    c.effects = Effects::paper();
    c.model.eps_p = 0.005;
    c.model.cap = PlasticCap::r0;
    c.contacts.skin = 0.3;
    c.check();
    c.sort_spatially();
    Integrator integ;
    integ.dt = 0.1;
    integ.deformation.reference = c.box;
    integ.deformation.t_reference = c.time;
    integ.deformation.compaction = StrainSchedule::constant(5e-3);
    integ.setup(c);
    (void)compute_forces(c, true);
    if (steps > 0) integ.run(c, steps);
    return c;
  };
  // Dumps compared line by line. A dump's rows are by id, so this compares
  // each particle's position, image flags, velocity, force and excess
  // strain per id, and the box. Bit for bit is what to expect:
  // sort_spatially orders by (cell, id), a function of the positions and
  // ids alone, so the export (rows by id) and the checkpoint (the run's
  // memory order) land in the same memory order, and with it the same bond
  // rows, contact list and order of every force sum.
  auto md_dump = [&](std::int64_t steps) {
    const fs::path out = dir / ("md" + std::to_string(steps) + ".dump");
    run(md + " --steps " + std::to_string(steps) + " --dump " + out.string() + " >/dev/null 2>&1", status);
    REQUIRE(status == 0);
    std::ifstream in(out);
    std::stringstream t;
    t << in.rdbuf();
    return t.str();
  };
  auto dump_of = [&](const System& c) {
    std::ostringstream t;
    write_lammps_dump(c, t);
    return t.str();
  };

  SECTION("at step 0: the checkpoint's forces") {
    const System c = from_checkpoint(0);
    CHECK(md_dump(0) == dump_of(c));
    // and the forces of the checkpoint's state in the run's own memory
    // order (a contact list built for it, as a resumed job builds one): the
    // same terms summed in another order, round-off, 1e-12 of the largest
    System r = read_checkpoint(ck).system;
    Integrator own;
    own.dt = 0.1;
    own.setup(r);
    (void)compute_forces(r, false);
    std::map<std::int64_t, std::size_t> at;
    for (std::size_t k = 0; k < c.size(); ++k) at[c.particles.id[k]] = k;
    double fmax = 0;
    for (const Vec3& f : r.particles.f) fmax = std::max(fmax, norm(f));
    REQUIRE(fmax > 0);
    for (std::size_t i = 0; i < r.size(); ++i)
      CHECK(norm(c.particles.f[at.at(r.particles.id[i])] - r.particles.f[i]) <= 1e-12 * fmax);
  }
  SECTION("after 60 steps of compaction: the same state as continuing the checkpoint") {
    const System c = from_checkpoint(60);
    // yielding went on in those steps: e_p moved on some bonds
    std::map<std::pair<std::int64_t, std::int64_t>, double> before;
    for (const BondPair& b : s.bonds.pairs()) before[std::minmax(s.particles.id[b.i], s.particles.id[b.j])] = b.e_p;
    std::size_t moved = 0;
    for (const BondPair& b : c.bonds.pairs())
      moved += before.at(std::minmax(c.particles.id[b.i], c.particles.id[b.j])) != b.e_p;
    CHECK(moved > 0);
    CHECK(md_dump(60) == dump_of(c));
  }
  SECTION("without the bonds' comments md starts from other forces (what the comments are for)") {
    // the Bonds lines cut at their '#': r0 = length at load, e_p = 0
    std::ifstream in(data);
    std::string text;
    bool bonds = false;
    for (std::string l; std::getline(in, l);) {
      bonds = bonds || l.rfind("Bonds", 0) == 0;
      text += (bonds && !l.empty() && l[0] != 'B' ? l.substr(0, l.find(" # ")) : l) + "\n";
    }
    in.close();
    {
      std::ofstream out(data);
      out << text;
    }
    DataFileInfo info;
    (void)read_lammps_data(data.string(), &info);
    REQUIRE_FALSE(info.bond_history);
    CHECK(md_dump(0) != dump_of(from_checkpoint(0)));
  }
}

TEST_CASE("export picks the format from --out and refuses a state named twice", "[cli][export][h5md]") {
  const fs::path dir = scratch("format");
  const fs::path ck = dir / "c.h5";
  write_checkpoint(ck, scene(), {});
  int status = -1;
  run(std::string(GP_BINARY) + " export --checkpoint " + ck.string() + " --out " + (dir / "a.data").string() +
          " >/dev/null",
      status);
  CHECK(status == 0);
  std::ifstream a(dir / "a.data");
  std::string first;
  std::getline(a, first);
  CHECK(first.rfind("LAMMPS data file written by grainpress " + version_string(), 0) == 0);
  run(std::string(GP_BINARY) + " export --checkpoint " + ck.string() + " --format dump --out " +
          (dir / "b.data").string() + " >/dev/null",
      status);
  CHECK(status == 0);
  std::ifstream b(dir / "b.data");
  std::getline(b, first);
  CHECK(first.rfind("ITEM: TIMESTEP", 0) == 0);
  const std::string err = run(std::string(GP_BINARY) + " export --checkpoint " + ck.string() + " --job x --out " +
                                  (dir / "c.dump").string() + " 2>&1",
                              status);
  CHECK(status == 2);
  CHECK(err.find("one of them") != std::string::npos);
  CHECK(!fs::exists(dir / "c.dump"));
}
