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
#include <string>
#include <vector>

#include "campaign/checkpoint/checkpoint.hpp"
#include "core/backend/backend.hpp"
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

TEST_CASE("A checkpoint's H5MD rows are in id order - with positions relative to the box origin", "[checkpoint][h5md]") {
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

TEST_CASE("An exported data file holds the checkpoint's particles and bonds exactly - and with r0 and e_p its forces",
          "[cli][export][h5md]") {
  const System s = scene();
  const fs::path dir = scratch("export");
  const fs::path ck = dir / "c.h5", data = dir / "c.data";
  write_checkpoint(ck, s, {});
  int status = -1;
  run(std::string(GP_BINARY) + " export --checkpoint " + ck.string() + " --out " + data.string() + " >/dev/null", status);
  REQUIRE(status == 0);
  System d = read_lammps_data(data.string());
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
  CHECK(same_bits(d.box.lo, s.box.lo));
  // edges come back as (lo + L) - lo: within an ulp of lo + L
  CHECK(std::abs(d.box.lx - s.box.lx) <= 4e-16 * (std::abs(s.box.lo.x) + s.box.lx));
  // the same bonds (by id pair); r0 and e_p are not in the format: a reader
  // builds them stress-free, so the checkpoint's go back in by id pair
  std::map<std::pair<std::int64_t, std::int64_t>, BondPair> bonds;
  for (const BondPair& b : s.bonds.pairs())
    bonds[std::minmax(s.particles.id[b.i], s.particles.id[b.j])] = b;
  const std::vector<BondPair> loaded = d.bonds.pairs();
  REQUIRE(loaded.size() == bonds.size());
  std::vector<BondPair> with_history;
  for (const BondPair& b : loaded) {
    const auto it = bonds.find(std::minmax(d.particles.id[b.i], d.particles.id[b.j]));
    REQUIRE(it != bonds.end());
    with_history.push_back({b.i, b.j, it->second.r0, it->second.e_p, it->second.activated});
  }
  d.bonds = Bonds::from_pairs(d.size(), with_history);
  d.model = s.model;
  d.effects = s.effects;
  d.contacts.skin = s.contacts.skin;
  Integrator fresh;  // d's contact list: built at load, as `grainpress md` does
  fresh.dt = 0.1;
  fresh.setup(d);
  System c = s;
  compute_forces(c, false);
  compute_forces(d, false);
  // same positions and bonds: the forces differ by the order of summation
  // only (memory order and contact-list order): round-off, 1e-12 of the
  // largest force
  double fmax = 0;
  for (const Vec3& f : c.particles.f) fmax = std::max(fmax, norm(f));
  REQUIRE(fmax > 0);
  for (std::size_t i = 0; i < s.size(); ++i)
    CHECK(norm(d.particles.f[at.at(s.particles.id[i])] - c.particles.f[i]) <= 1e-12 * fmax);
}

TEST_CASE("export picks the format from --out and refuses a state named twice", "[cli][export][h5md]") {
  const fs::path dir = scratch("format");
  const fs::path ck = dir / "c.h5";
  write_checkpoint(ck, scene(), {});
  int status = -1;
  run(std::string(GP_BINARY) + " export --checkpoint " + ck.string() + " --out " + (dir / "a.data").string() + " >/dev/null", status);
  CHECK(status == 0);
  std::ifstream a(dir / "a.data");
  std::string first;
  std::getline(a, first);
  CHECK(first.rfind("LAMMPS data file written by grainpress " + version_string(), 0) == 0);
  run(std::string(GP_BINARY) + " export --checkpoint " + ck.string() + " --format dump --out " + (dir / "b.data").string() + " >/dev/null", status);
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
