// Checkpoints: a System written and read back is the same bit for bit, a
// resumed run continues with the same bits, damaged files are rejected with
// an exception and CheckpointSet falls back to an older file; the file is
// laid out as H5MD.
#include <hdf5.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include <unistd.h>

#include "campaign/checkpoint/checkpoint.hpp"
#include "campaign/checkpoint/checkpoint_set.hpp"
#include "core/integrate/velocity_verlet.hpp"
#include "core/system/system.hpp"

using namespace gp;
using namespace gp::checkpoint;
namespace fs = std::filesystem;

namespace {

// Every scratch file of this run lives under one directory, removed at exit.
struct ScratchRoot {
  fs::path path = fs::temp_directory_path() / ("gp_test_checkpoint_" + std::to_string(::getpid()));
  ~ScratchRoot() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
} scratch_root;

fs::path scratch(const std::string& name) {
  const fs::path p = scratch_root.path / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

double uniform(std::mt19937_64& g) { return double(g() >> 11) * 0x1.0p-53; }

// Two grains cut from a jiggled 5x5x5 lattice (spacing 0.95 d) in a sheared
// periodic box: bonds within each grain up to 1.5 x spacing, contacts across
// the grain boundary. Compacted for 40 steps so that forces, velocities, the
// contact list and some plastic bonds all exist.
struct Scene {
  System s;
  Integrator integ;
};

Scene make_scene() {
  Scene sc;
  System& s = sc.s;
  const int n = 5;
  const double a = 0.95;
  s.box = Box::cube(n * a);
  s.box.xy = 0.3;
  s.box.xz = 0.1;
  s.box.yz = -0.2;
  std::mt19937_64 g(12345);
  std::int64_t id = 1;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const Vec3 f{(x + 0.5 + 0.1 * (uniform(g) - 0.5)) / n, (y + 0.5 + 0.1 * (uniform(g) - 0.5)) / n,
                     (z + 0.5 + 0.1 * (uniform(g) - 0.5)) / n};
        s.particles.add(id++, s.box.to_cartesian(f), x < 3 ? 1 : 2, x < 3 ? 1 : 2);
      }
  for (Vec3& v : s.particles.v) v = 0.02 * Vec3{uniform(g) - 0.5, uniform(g) - 0.5, uniform(g) - 0.5};
  std::vector<BondPair> pairs;
  const std::size_t np = s.size();
  for (std::size_t i = 0; i < np; ++i)
    for (std::size_t j = i + 1; j < np; ++j) {
      if (s.particles.grain[i] != s.particles.grain[j]) continue;
      const double r = norm(s.box.minimum_image(s.particles.x[j] - s.particles.x[i]));
      if (r < 1.5 * a) pairs.push_back({std::uint32_t(i), std::uint32_t(j), r});
    }
  // some bonds start with a plastic history
  for (std::size_t b = 0; b < pairs.size(); b += 7) {
    pairs[b].e_p = 0.01 * (1.0 + uniform(g));
    pairs[b].activated = true;
  }
  s.bonds = Bonds::from_pairs(np, pairs);
  s.effects = Effects::paper();
  s.model.eps_p = 0.02;
  s.sort_spatially();  // ids no longer in index order: the order must survive
  s.nonaffine.assign(np, Vec3{});
  s.contacts.skin = 0.05;  // a thin skin: the list is rebuilt every few dozen steps
  sc.integ.dt = 0.1;
  sc.integ.deformation.reference = s.box;
  sc.integ.deformation.compaction = StrainSchedule({RateSegment{1e-3, 0.002}, RateSegment{2e-3}});
  sc.integ.deformation.shear_rate_xy = 1e-4;
  sc.integ.run(s, 40);
  return sc;
}

CheckpointExtra make_extra(const Scene& sc) {
  CheckpointExtra x;
  x.job_params = R"({"eps_p":0.02,"seed":12345,"kind":"compact"})";
  x.deformation = sc.integ.deformation;
  std::mt19937_64 rng(99);
  rng.discard(17);
  std::ostringstream os;
  os << rng;
  x.rng_state = os.str();
  x.max_bond_strain = 0.0123456789;
  x.values = {{"next_target_phi", 0.7}, {"wall_seconds_so_far", 12.5}};
  return x;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_box(const Box& a, const Box& b) { return std::memcmp(&a, &b, sizeof(Box)) == 0; }  // 9 doubles, no padding

void require_identical(const System& a, const System& b) {
  CHECK(same_box(a.box, b.box));
  CHECK(a.particles.n_local == b.particles.n_local);
  CHECK(a.particles.n_ghost == b.particles.n_ghost);
  CHECK(same_bits(a.particles.id, b.particles.id));
  CHECK(same_bits(a.particles.type, b.particles.type));
  CHECK(same_bits(a.particles.grain, b.particles.grain));
  CHECK(same_bits(a.particles.x, b.particles.x));
  CHECK(same_bits(a.particles.v, b.particles.v));
  CHECK(same_bits(a.particles.f, b.particles.f));
  CHECK(same_bits(a.particles.image, b.particles.image));
  CHECK(same_bits(a.bonds.offset, b.bonds.offset));
  CHECK(same_bits(a.bonds.partner, b.bonds.partner));
  CHECK(same_bits(a.bonds.r0, b.bonds.r0));
  CHECK(same_bits(a.bonds.e_p, b.bonds.e_p));
  CHECK(same_bits(a.bonds.activated, b.bonds.activated));
  const Model &ma = a.model, &mb = b.model;
  for (auto f : {&Model::k, &Model::k_contact, &Model::k_cubic, &Model::gamma, &Model::d, &Model::mass, &Model::eps_p,
                 &Model::drag, &Model::wall_radius, &Model::k_wall})
    CHECK(same_bits(ma.*f, mb.*f));
  CHECK(ma.damping_weight == mb.damping_weight);
  CHECK(ma.cap == mb.cap);
  CHECK(ma.wall_centre == mb.wall_centre);
  CHECK(a.effects == b.effects);
  CHECK(same_bits(a.contacts.cutoff, b.contacts.cutoff));
  CHECK(same_bits(a.contacts.skin, b.contacts.skin));
  CHECK(same_bits(a.contacts.offset, b.contacts.offset));
  CHECK(a.contacts.entries == b.contacts.entries);
  CHECK(a.contacts.builds == b.contacts.builds);
  CHECK(same_bits(a.contacts.s_ref, b.contacts.s_ref));
  CHECK(same_box(a.contacts.box_ref, b.contacts.box_ref));
  CHECK(a.step == b.step);
  CHECK(same_bits(a.time, b.time));
  CHECK(a.step_origin == b.step_origin);
  CHECK(same_bits(a.time_origin, b.time_origin));
  CHECK(same_bits(a.clock_dt, b.clock_dt));
  CHECK(same_bits(a.nonaffine, b.nonaffine));
  CHECK(a.forces_current == b.forces_current);
}

std::vector<char> slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}
void spit(const fs::path& p, const std::vector<char>& bytes, std::size_t n) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(n));
}

// File offset and size of the first chunk of a dataset (HDF5 API).
std::pair<haddr_t, hsize_t> first_chunk(const fs::path& file, const char* dataset) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
  REQUIRE(d >= 0);
  hsize_t offset[3];
  unsigned mask = 0;
  haddr_t addr = 0;
  hsize_t size = 0;
  const hid_t space = H5Dget_space(d);
  REQUIRE(H5Dget_chunk_info(d, space, 0, offset, &mask, &addr, &size) >= 0);
  H5Sclose(space);
  H5Dclose(d);
  H5Fclose(f);
  return {addr, size};
}

void flip_byte(const fs::path& p, std::size_t at) {
  std::vector<char> bytes = slurp(p);
  REQUIRE(at < bytes.size());
  bytes[at] = char(bytes[at] ^ 0x10);
  spit(p, bytes, bytes.size());
}

}  // namespace

TEST_CASE("A checkpoint read back is the written System - bit for bit in every array and field", "[checkpoint]") {
  const Scene sc = make_scene();
  const System& s = sc.s;
  // the scene exercises what a checkpoint must carry
  REQUIRE(s.forces_current);
  REQUIRE(s.contacts.valid());
  REQUIRE(s.contacts.builds > 0);
  REQUIRE(!s.contacts.entries.empty());
  REQUIRE(s.bonds.count_activated() > 0);
  REQUIRE(!s.box.orthogonal());
  bool ids_permuted = false;
  for (std::size_t i = 0; i < s.size(); ++i) ids_permuted |= s.particles.id[i] != std::int64_t(i + 1);
  REQUIRE(ids_permuted);

  const fs::path dir = scratch("roundtrip");
  const fs::path file = dir / "a.h5";
  const CheckpointExtra x = make_extra(sc);
  write_checkpoint(file, s, x);
  CHECK(!fs::exists(dir / "a.h5.tmp"));

  const Checkpoint c = read_checkpoint(file);
  require_identical(s, c.system);
  CHECK(c.extra.job_params == x.job_params);
  CHECK(c.extra.rng_state == x.rng_state);
  CHECK(same_bits(c.extra.max_bond_strain, x.max_bond_strain));
  CHECK(c.extra.values == x.values);
  const Deformation &d0 = x.deformation, &d1 = c.extra.deformation;
  CHECK(same_box(d0.reference, d1.reference));
  CHECK(same_bits(d0.t_reference, d1.t_reference));
  REQUIRE(d0.compaction.segments().size() == d1.compaction.segments().size());
  for (std::size_t k = 0; k < d0.compaction.segments().size(); ++k) {
    CHECK(same_bits(d0.compaction.segments()[k].rate, d1.compaction.segments()[k].rate));
    CHECK(same_bits(d0.compaction.segments()[k].until_strain, d1.compaction.segments()[k].until_strain));
  }
  CHECK(same_bits(d0.shear_rate_xy, d1.shear_rate_xy));
  CHECK((d0.u_xy == d1.u_xy && d0.u_xz == d1.u_xz && d0.u_yz == d1.u_yz));
}

TEST_CASE("A run resumed from a checkpoint continues with the same bits as one never interrupted", "[checkpoint]") {
  Scene sc = make_scene();
  const fs::path file = scratch("resume") / "b.h5";
  write_checkpoint(file, sc.s, make_extra(sc));
  sc.integ.run(sc.s, 60);  // the uninterrupted run, through contact-list rebuilds

  Checkpoint c = read_checkpoint(file);
  Integrator resumed;
  resumed.dt = c.system.clock_dt;
  resumed.deformation = c.extra.deformation;
  resumed.run(c.system, 60);
  CHECK(c.system.contacts.builds == sc.s.contacts.builds);
  CHECK(c.system.contacts.builds > make_scene().s.contacts.builds);  // the 60 steps rebuilt the list
  require_identical(sc.s, c.system);
}

TEST_CASE("The same state written twice gives the same bytes - the file holds no clock time", "[checkpoint]") {
  // HDF5 stamps object headers with the time of day unless told not to;
  // the writer tells it, so a checkpoint depends on the state alone.
  const Scene sc = make_scene();
  const fs::path dir = scratch("same_bytes");
  write_checkpoint(dir / "a.h5", sc.s, make_extra(sc));
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // the stamps count seconds
  write_checkpoint(dir / "b.h5", sc.s, make_extra(sc));
  const std::vector<char> a = slurp(dir / "a.h5"), b = slurp(dir / "b.h5");
  REQUIRE(a.size() > 1000);
  CHECK(a == b);
}

TEST_CASE("A checkpoint file is laid out as H5MD 1.1", "[checkpoint]") {
  const Scene sc = make_scene();
  const fs::path file = scratch("h5md") / "c.h5";
  write_checkpoint(file, sc.s, make_extra(sc));
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  for (const char* p : {"/h5md", "/h5md/author", "/h5md/creator", "/particles", "/particles/all", "/particles/all/box",
                        "/particles/all/box/edges", "/particles/all/position", "/particles/all/position/value",
                        "/particles/all/position/step", "/particles/all/position/time", "/particles/all/velocity/value",
                        "/particles/all/force/value", "/particles/all/image/value", "/particles/all/id",
                        "/particles/all/species", "/connectivity", "/connectivity/all_bonds"}) {
    INFO(p);
    CHECK(H5Lexists(f, p, H5P_DEFAULT) > 0);
  }
  int version[2] = {0, 0};
  const hid_t a = H5Aopen_by_name(f, "/h5md", "version", H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(a >= 0);
  REQUIRE(H5Aread(a, H5T_NATIVE_INT, version) >= 0);
  H5Aclose(a);
  CHECK((version[0] == 1 && version[1] == 1));
  // position/value is [frames = 1, N, 3], Fletcher32-filtered
  const hid_t d = H5Dopen2(f, "/particles/all/position/value", H5P_DEFAULT);
  const hid_t sp = H5Dget_space(d);
  hsize_t dims[3];
  REQUIRE(H5Sget_simple_extent_ndims(sp) == 3);
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  CHECK((dims[0] == 1 && dims[1] == sc.s.size() && dims[2] == 3));
  const hid_t dcpl = H5Dget_create_plist(d);
  bool fletcher = false;
  for (int k = 0; k < H5Pget_nfilters(dcpl); ++k) {
    unsigned flags = 0;
    size_t nelem = 0;
    fletcher |=
        H5Pget_filter2(dcpl, unsigned(k), &flags, &nelem, nullptr, 0, nullptr, nullptr) == H5Z_FILTER_FLETCHER32;
  }
  CHECK(fletcher);
  H5Pclose(dcpl);
  H5Sclose(sp);
  H5Dclose(d);
  // box edges: rows are the triclinic edge vectors a, b, c
  double e[9];
  const hid_t ed = H5Dopen2(f, "/particles/all/box/edges/value", H5P_DEFAULT);
  REQUIRE(H5Dread(ed, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, e) >= 0);
  H5Dclose(ed);
  const Box& b = sc.s.box;
  CHECK((e[0] == b.lx && e[3] == b.xy && e[4] == b.ly && e[6] == b.xz && e[7] == b.yz && e[8] == b.lz));
  CHECK((e[1] == 0 && e[2] == 0 && e[5] == 0));
  H5Fclose(f);
}

TEST_CASE("Truncated or corrupted checkpoints are rejected with an exception - never a crash", "[checkpoint]") {
  const Scene sc = make_scene();
  const fs::path dir = scratch("damage");
  const fs::path good = dir / "good.h5";
  write_checkpoint(good, sc.s, make_extra(sc));
  const std::vector<char> bytes = slurp(good);
  REQUIRE(bytes.size() > 1000);

  SECTION("truncated at several sizes") {
    const fs::path bad = dir / "truncated.h5";
    for (std::size_t n : {std::size_t(0), std::size_t(7), std::size_t(512), bytes.size() / 4, bytes.size() / 2,
                          3 * bytes.size() / 4, bytes.size() - 100, bytes.size() - 1}) {
      INFO("truncated to " << n << " of " << bytes.size() << " bytes");
      spit(bad, bytes, n);
      CHECK_THROWS_AS(read_checkpoint(bad), CheckpointError);
    }
  }
  SECTION("one flipped byte in the middle of the positions") {
    const fs::path bad = dir / "flipped.h5";
    fs::copy_file(good, bad);
    const auto [addr, size] = first_chunk(bad, "/particles/all/position/value");
    flip_byte(bad, std::size_t(addr + size / 2));
    CHECK_THROWS_WITH(read_checkpoint(bad), Catch::Contains("position/value"));
  }
  SECTION("one flipped byte in the bond history") {
    const fs::path bad = dir / "flipped_bonds.h5";
    fs::copy_file(good, bad);
    const auto [addr, size] = first_chunk(bad, "/grainpress/bonds/e_p");
    flip_byte(bad, std::size_t(addr + size / 2));
    CHECK_THROWS_AS(read_checkpoint(bad), CheckpointError);
  }
  SECTION("a chunk index that gives a chunk fewer bytes than its checksum") {
    // HDF5 1.10's Fletcher32 filter reads before its buffer on such a chunk
    // (tests/fuzz/regressions/checkpoint/hdf5_fletcher32_chunk_shorter_than_checksum.h5);
    // the reader refuses it first. The v1 B-tree key of a chunk starts with its
    // stored size (4 bytes) 24 bytes after the node's "TREE" signature (HDF5
    // file format specification, "Version 1 B-trees"), followed by its address.
    const fs::path bad = dir / "short_chunk.h5";
    const auto [addr, size] = first_chunk(good, "/particles/all/position/value");
    std::vector<char> b = bytes;
    std::size_t patched = 0;
    for (std::size_t p = 0; p + 80 < b.size(); ++p) {
      if (std::memcmp(b.data() + p, "TREE", 4) != 0 || b[p + 4] != 1) continue;
      std::uint32_t stored = 0;
      std::memcpy(&stored, b.data() + p + 24, 4);
      bool points_at_chunk = false;
      for (std::size_t q = p + 32; q + 8 <= p + 24 + 8 + 8 * 4 + 8; ++q) {
        std::uint64_t a = 0;
        std::memcpy(&a, b.data() + q, 8);
        points_at_chunk = points_at_chunk || a == addr;
      }
      if (stored != size || !points_at_chunk) continue;
      const std::uint32_t two = 2;
      std::memcpy(b.data() + p + 24, &two, 4);
      ++patched;
    }
    REQUIRE(patched == 1);
    spit(bad, b, b.size());
    CHECK_THROWS_WITH(read_checkpoint(bad), Catch::Contains("position/value") && Catch::Contains("stored in 2 bytes"));
  }
  SECTION("a missing file") { CHECK_THROWS_AS(read_checkpoint(dir / "none.h5"), CheckpointError); }
  SECTION("a file that is not HDF5") {
    const fs::path bad = dir / "text.h5";
    std::ofstream(bad) << "not a checkpoint\n";
    CHECK_THROWS_AS(read_checkpoint(bad), CheckpointError);
  }
  // a rejected file leaves no HDF5 object open (the handles are closed on every error path)
  CHECK(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) == 0);
  read_checkpoint(good);  // the original is untouched and still reads
}

TEST_CASE("latest_good falls back to the previous checkpoint when the newest is damaged", "[checkpoint]") {
  Scene sc = make_scene();
  const fs::path dir = scratch("set");
  const CheckpointSet set(dir, "job0abc");
  const CheckpointExtra x = make_extra(sc);
  std::vector<std::int64_t> steps;
  for (int k = 0; k < 3; ++k) {
    set.write(sc.s, x);
    steps.push_back(sc.s.step);
    sc.integ.run(sc.s, 5);
  }
  REQUIRE(set.list().size() == 3);
  CHECK(set.list().front().step == steps[2]);

  SECTION("all good: the newest") {
    const auto r = set.latest_good();
    REQUIRE(r.found());
    CHECK(r.step == steps[2]);
    CHECK(r.rejected.empty());
  }
  SECTION("newest flipped: the previous one, with the reason") {
    const fs::path newest = set.path_for(steps[2]);
    const auto [addr, size] = first_chunk(newest, "/particles/all/velocity/value");
    flip_byte(newest, std::size_t(addr + size / 2));
    const auto r = set.latest_good();
    REQUIRE(r.found());
    CHECK(r.step == steps[1]);
    CHECK(r.checkpoint->system.step == steps[1]);
    REQUIRE(r.rejected.size() == 1);
    CHECK(r.rejected[0].path == newest);
    CHECK_THAT(r.rejected[0].reason, Catch::Contains(newest.string()));
  }
  SECTION("two newest truncated: the oldest") {
    for (int k : {1, 2}) {
      const auto bytes = slurp(set.path_for(steps[k]));
      spit(set.path_for(steps[k]), bytes, bytes.size() / 2);
    }
    const auto r = set.latest_good();
    REQUIRE(r.found());
    CHECK(r.step == steps[0]);
    CHECK(r.rejected.size() == 2);
  }
  SECTION("a filter skips files silently (issue 7's branch points)") {
    const auto r = set.latest_good([&](const Checkpoint& c) { return c.system.step < steps[2]; });
    REQUIRE(r.found());
    CHECK(r.step == steps[1]);
    CHECK(r.rejected.empty());
  }
  SECTION("prune keeps the newest and removes stale temporaries") {
    std::ofstream(dir / "job0abc.000000000001.h5.tmp") << "half-written";
    const auto removed = set.prune(2);
    CHECK(removed.size() == 2);
    const auto left = set.list();
    REQUIRE(left.size() == 2);
    CHECK(left[0].step == steps[2]);
    CHECK(left[1].step == steps[1]);
    CHECK(!fs::exists(dir / "job0abc.000000000001.h5.tmp"));
  }
}

TEST_CASE("The checkpoint covers every field of the state", "[checkpoint]") {
  // Sizes of the structs as campaign/checkpoint/checkpoint.cpp knows them. A
  // failure here means a field was added: write and read it there, list it in
  // schemas/checkpoint.md, then update the size (or add it to the exceptions).
  CHECK(sizeof(Model) == 120);
  CHECK(sizeof(Box) == 72);
  CHECK(sizeof(Deformation) == 192);
  CHECK(sizeof(Particles) == 184);
  // Exception: Bonds::half (200 bytes), derived from the rows by from_pairs.
  CHECK(sizeof(Bonds) == 120 + 200);
  // Exception: ContactList::build_seconds (8 bytes), a wall-time statistic for
  // the benchmarks that a restart does not need, may or may not be there.
  // Exception: ContactList::generation (8 bytes), which tells an in-memory
  // bound on the motion since the build which list it was made for (a
  // restored list has no such bound: its first check is exact).
  const std::size_t build_seconds = sizeof(ContactList) == 184 ? 8 : 0;
  CHECK(sizeof(ContactList) == 168 + 8 + build_seconds);
  // Exception: System::watch_bond_strain and watched_bond_strain (9 bytes, 8
  // with the padding after forces_current),
  // which the compaction job that switches them on keeps in its checkpoint's
  // job values (campaign/run/jobs.cpp), not in the state.
  // Exception: System::scratch (24 bytes: a pointer, its deleter and its
  // type's tag), the opaque handle to the CPU layer's thread ranges (how
  // the force call's threads split the bonds, the cross bonds of their
  // ranges and the blocks' readers, derived from the bonds and the contact
  // list), which the result does not depend on and a copy does not carry.
  CHECK(sizeof(System) == 768 + 8 + build_seconds + 8 + 200 + 24);  // 768: with nonaffine_comp (24)
}
