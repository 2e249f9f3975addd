#include "campaign/checkpoint/checkpoint.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <pwd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <numeric>
#include <unordered_map>

#include "campaign/checkpoint/hdf5.hpp"
#include "core/state/model_params.hpp"
#include "core/version.hpp"

namespace gp::checkpoint {

// A field added to Model, Box, Deformation, ContactList, Particles, Bonds or
// System must be added here too, or a resumed run silently loses it: the test
// "The checkpoint covers every field of the state" (tests/test_checkpoint.cpp)
// checks their sizes and fails until the field is written, read and listed
// in schemas/checkpoint.md (or declared as not needed for a restart).
static_assert(sizeof(Vec3) == 3 * sizeof(double) && sizeof(std::array<int, 3>) == 3 * sizeof(int));
static_assert(std::endian::native == std::endian::little, "the superblock is read in place (Writer::finish)");

namespace {

// Of the whole layout; raise when it changes. 2: the H5MD view in id order
// with positions relative to the box origin, the exact positions and the
// memory order in /grainpress/particles (1: the H5MD view was the memory
// order with the origin included; still read).
constexpr int format_version = 2;

// The HDF5 layer: campaign/checkpoint/hdf5.hpp.
using hdf5::Hid;
using hdf5::Reader;
using hdf5::Writer;
using hdf5::quiet_hdf5;
using hdf5::write_image;

// ---------------------------------------------------------------------------
// Pieces shared by writer and reader.

// The doubles of an array of Vec3 (checked above to be 3 packed doubles).
const double* doubles(const std::vector<Vec3>& v) { return reinterpret_cast<const double*>(v.data()); }

std::array<double, 9> box_fields(const Box& b) { return {b.lo.x, b.lo.y, b.lo.z, b.lx, b.ly, b.lz, b.xy, b.xz, b.yz}; }
Box box_from(const std::vector<double>& v) {
  Box b;
  b.lo = {v[0], v[1], v[2]};
  b.lx = v[3];
  b.ly = v[4];
  b.lz = v[5];
  b.xy = v[6];
  b.xz = v[7];
  b.yz = v[8];
  return b;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}
std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::size_t a = 0;
  while (a < s.size()) {
    std::size_t b = s.find(',', a);
    if (b == std::string::npos) b = s.size();
    out.push_back(s.substr(a, b - a));
    a = b + 1;
  }
  return out;
}

void fsync_path(const std::filesystem::path& p, bool directory, const std::string& what) {
  const int fd = ::open(p.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0)
    throw CheckpointError("checkpoint '" + what + "': cannot open " + p.string() + " to sync: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0)
    throw CheckpointError("checkpoint '" + what + "': fsync of " + p.string() + " failed: " + std::strerror(err));
}

// The H5MD author: $USER, else the passwd entry of the effective user
// (batch systems and containers often leave $USER unset), else "unknown".
std::string author_name() {
  if (const char* user = std::getenv("USER"); user && *user) return user;
  if (const passwd* pw = ::getpwuid(::geteuid()); pw && pw->pw_name && *pw->pw_name) return pw->pw_name;
  return "unknown";
}

// A position in the H5MD view: relative to the box origin. Not exactly
// invertible ((x - lo) + lo may differ from x in the last bit), so the
// restart reads /grainpress/particles/position instead.
Vec3 relative_position(const Vec3& x, const Vec3& lo) { return {x.x - lo.x, x.y - lo.y, x.z - lo.z}; }

void write_file(Writer& w, const System& s, const CheckpointExtra& x) {
  const Particles& p = s.particles;
  const hsize_t n = p.n_local;
  if (p.n_ghost != 0) w.fail("ghost particles cannot be checkpointed (domain decomposition is not supported)");
  if (p.id.size() != n || p.x.size() != n || p.v.size() != n || p.f.size() != n || p.image.size() != n ||
      p.type.size() != n || p.grain.size() != n)
    w.fail("particle arrays of unequal length");

  // H5MD header
  w.group("/h5md");
  const std::int32_t version[2] = {1, 1};
  w.attr_array("/h5md", "version", version, 2, false);
  w.group("/h5md/author");
  w.attr_strings("/h5md/author", "name", {author_name()}, false);
  w.group("/h5md/creator");
  w.attr_strings("/h5md/creator", "name", {"grainpress"}, false);
  w.attr_strings("/h5md/creator", "version", {version_string()}, false);

  // The H5MD view (format 2): rows in id order, positions relative to the
  // box origin. row_of[k] is the row of the particle at memory index k.
  std::vector<std::size_t> by_id(n);
  std::iota(by_id.begin(), by_id.end(), std::size_t(0));
  std::sort(by_id.begin(), by_id.end(), [&](std::size_t i, std::size_t j) { return p.id[i] < p.id[j]; });
  if (n > 0xffffffffULL) w.fail("more than 2^32 - 1 particles");
  std::vector<std::uint32_t> row_of(n);
  for (std::size_t r = 0; r < n; ++r) row_of[by_id[r]] = std::uint32_t(r);
  std::vector<double> rel(3 * n), vel(3 * n), frc(3 * n);
  std::vector<std::int32_t> img(3 * n), species(n), grain(n);
  std::vector<std::int64_t> ids(n);
  for (std::size_t r = 0; r < n; ++r) {
    const std::size_t i = by_id[r];
    const Vec3 rx = relative_position(p.x[i], s.box.lo);
    for (int c = 0; c < 3; ++c) {
      rel[3 * r + c] = rx[c];
      vel[3 * r + c] = p.v[i][c];
      frc[3 * r + c] = p.f[i][c];
      img[3 * r + c] = p.image[i][c];
    }
    ids[r] = p.id[i];
    species[r] = p.type[i];
    grain[r] = p.grain[i];
  }

  // No `unit` attributes: the model's units are reduced (d, m, k, tau; see
  // /grainpress@units) and H5MD readers know physical units only: MDAnalysis
  // 2.4 refuses a file whose `unit` it does not know, whatever its
  // convert_units, and opens one without units given convert_units=False.
  // particles: time-dependent elements with one frame, fixed id/species/grain;
  // every element's step and time are hard links to position's (one frame)
  w.group("/particles");
  w.group("/particles/all");
  w.group("/particles/all/position");
  w.dataset("/particles/all/position/step", &s.step, {1}, false);
  w.dataset("/particles/all/position/time", &s.time, {1}, false);
  auto element = [&](const std::string& name) {
    w.group(name);
    w.link("/particles/all/position/step", name + "/step");
    w.link("/particles/all/position/time", name + "/time");
  };
  w.group("/particles/all/box");
  w.attr<std::int32_t>("/particles/all/box", "dimension", 3, false);
  w.attr_strings("/particles/all/box", "boundary", {"periodic", "periodic", "periodic"}, false);
  element("/particles/all/box/edges");
  // rows are the edge vectors a, b, c (H5MD's triclinic form)
  const double edges[9] = {s.box.lx, 0, 0, s.box.xy, s.box.ly, 0, s.box.xz, s.box.yz, s.box.lz};
  w.dataset("/particles/all/box/edges/value", edges, {1, 3, 3}, false);
  w.dataset("/particles/all/position/value", rel, {1, n, 3});
  element("/particles/all/velocity");
  w.dataset("/particles/all/velocity/value", vel, {1, n, 3});
  element("/particles/all/force");
  w.dataset("/particles/all/force/value", frc, {1, n, 3});
  element("/particles/all/image");
  w.dataset("/particles/all/image/value", img, {1, n, 3});
  w.dataset("/particles/all/id", ids, {n});
  w.dataset("/particles/all/species", species, {n});
  w.dataset("/particles/all/grain", grain, {n});

  // bonds, each once, in the order of Bonds::pairs(); both copies must agree
  const std::vector<BondPair> pairs = s.bonds.pairs();
  const hsize_t nb = pairs.size();
  if (2 * nb != s.bonds.partner.size())
    w.fail("bond rows hold " + std::to_string(s.bonds.partner.size()) + " entries, not twice " + std::to_string(nb));
  std::vector<std::int64_t> ends(2 * nb);
  std::vector<double> r0(nb), e_p(nb);
  std::vector<std::uint8_t> activated(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const BondPair& q = pairs[b];
    ends[2 * b] = p.id[q.i];
    ends[2 * b + 1] = p.id[q.j];
    r0[b] = q.r0;
    e_p[b] = q.e_p;
    activated[b] = q.activated;
    // the copy in row j
    const auto first = s.bonds.partner.begin() + s.bonds.offset[q.j],
               last = s.bonds.partner.begin() + s.bonds.offset[q.j + 1];
    const auto it = std::lower_bound(first, last, q.i);
    const std::size_t k = std::size_t(it - s.bonds.partner.begin());
    if (it == last || *it != q.i || std::memcmp(&s.bonds.r0[k], &q.r0, 8) != 0 ||
        std::memcmp(&s.bonds.e_p[k], &q.e_p, 8) != 0 || (s.bonds.activated[k] != 0) != q.activated)
      w.fail("the two copies of bond " + std::to_string(p.id[q.i]) + "-" + std::to_string(p.id[q.j]) +
             " disagree (r0, e_p or activated)");
  }
  w.group("/connectivity");
  w.dataset("/connectivity/all_bonds", ends, {nb, 2});
  {
    hobj_ref_t ref;
    w.check(H5Rcreate(&ref, w.file, "/particles/all", H5R_OBJECT, -1), "reference to", "/particles/all");
    Hid space(w.check(H5Screate(H5S_SCALAR), "dataspace"), H5Sclose);
    Hid a(w.check(H5Acreate_by_name(w.file, "/connectivity/all_bonds", "particles_group", H5T_STD_REF_OBJ, space,
                                    H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                  "attribute particles_group"),
          H5Aclose);
    w.check(H5Awrite(a, H5T_STD_REF_OBJ, &ref), "cannot write", "particles_group");
  }

  // what an exact restart needs
  w.group("/grainpress");
  w.attr<std::int32_t>("/grainpress", "format_version", format_version);
  w.attr_strings("/grainpress", "units",
                 {"reduced: length d (particle diameter), mass m, force k d (k bond stiffness), time tau = sqrt(m/k)"},
                 false);
  w.group("/grainpress/clock");
  w.attr("/grainpress/clock", "step", s.step);
  w.attr("/grainpress/clock", "time", s.time);
  w.attr("/grainpress/clock", "step_origin", s.step_origin);
  w.attr("/grainpress/clock", "time_origin", s.time_origin);
  w.attr("/grainpress/clock", "clock_dt", s.clock_dt);
  w.attr<std::int32_t>("/grainpress/clock", "forces_current", s.forces_current ? 1 : 0);
  w.group("/grainpress/box");
  const auto bf = box_fields(s.box);
  w.attr_array("/grainpress/box", "lo_l_tilt", bf.data(), 9);
  w.group("/grainpress/particles");
  w.attr<std::int64_t>("/grainpress/particles", "n_local", std::int64_t(n));
  w.attr<std::int64_t>("/grainpress/particles", "n_ghost", 0);
  // the exact restart data: memory order and positions as they are
  w.dataset("/grainpress/particles/row_of", row_of, {n});
  w.dataset("/grainpress/particles/position", doubles(p.x), {n, 3});

  // non-affine displacement, tracked only while non-empty (length 0 or n)
  if (!s.nonaffine.empty() && s.nonaffine.size() != n) w.fail("non-affine displacements of unequal length");
  w.dataset("/grainpress/nonaffine", doubles(s.nonaffine), {s.nonaffine.size(), 3});
  // and its compensation (issue 24), so that a resumed sum goes on with the same bits
  if (!s.nonaffine.empty()) {
    std::vector<Vec3> comp = s.nonaffine_comp;
    comp.resize(s.nonaffine.size());  // none kept (a caller that set only the sum): zero
    w.dataset("/grainpress/nonaffine_compensation", doubles(comp), {comp.size(), 3});
  }

  w.group("/grainpress/bonds");
  w.attr<std::int64_t>("/grainpress/bonds", "rows", std::int64_t(s.bonds.offset.size()));
  w.dataset("/grainpress/bonds/r0", r0, {nb});
  w.dataset("/grainpress/bonds/e_p", e_p, {nb});
  w.dataset("/grainpress/bonds/activated", activated, {nb});

  // Every row of model_params (core/state/model_params.hpp), an attribute
  // named as the row: a double, an int32 0/1 flag, the cap as a string, a
  // point as 3 doubles.
  w.group("/grainpress/model");
  for (const ModelParam& f : model_params) {
    const std::string name(f.name);
    switch (f.kind) {
      case ParamKind::number: w.attr("/grainpress/model", name.c_str(), s.model.*f.number); break;
      case ParamKind::flag: w.attr<std::int32_t>("/grainpress/model", name.c_str(), s.model.*f.flag ? 1 : 0); break;
      case ParamKind::cap:
        w.attr_strings("/grainpress/model", name.c_str(), {s.model.*f.cap == PlasticCap::r0 ? "r0" : "r_eq"});
        break;
      case ParamKind::point: w.attr_array("/grainpress/model", name.c_str(), &(s.model.*f.point).x, 3); break;
    }
  }
  w.group("/grainpress/effects");
  w.attr_strings("/grainpress/effects", "names", {join(effect_names(s.effects))});

  const ContactList& c = s.contacts;
  w.group("/grainpress/contacts");
  w.attr("/grainpress/contacts", "cutoff", c.cutoff);
  w.attr("/grainpress/contacts", "skin", c.skin);
  w.attr<std::uint64_t>("/grainpress/contacts", "builds", c.builds);
  const auto rf = box_fields(c.box_ref);
  w.attr_array("/grainpress/contacts", "box_ref", rf.data(), 9);
  const hsize_t m = c.entries.size();
  std::vector<std::uint32_t> cj(m);
  std::vector<std::int8_t> cimg(3 * m);
  for (std::size_t k = 0; k < m; ++k) {
    cj[k] = c.entries[k].j;
    cimg[3 * k] = c.entries[k].ix;
    cimg[3 * k + 1] = c.entries[k].iy;
    cimg[3 * k + 2] = c.entries[k].iz;
  }
  w.dataset("/grainpress/contacts/offset", c.offset, {c.offset.size()});
  w.dataset("/grainpress/contacts/partner", cj, {m});
  w.dataset("/grainpress/contacts/image", cimg, {m, 3});
  w.dataset("/grainpress/contacts/s_ref", doubles(c.s_ref), {c.s_ref.size(), 3});

  const Deformation& d = x.deformation;
  w.group("/grainpress/deformation");
  const auto df = box_fields(d.reference);
  w.attr_array("/grainpress/deformation", "reference", df.data(), 9);
  w.attr("/grainpress/deformation", "t_reference", d.t_reference);
  w.attr("/grainpress/deformation", "shear_rate_xy", d.shear_rate_xy);
  w.attr("/grainpress/deformation", "shear_rate_xz", d.shear_rate_xz);
  w.attr("/grainpress/deformation", "shear_rate_yz", d.shear_rate_yz);
  const std::int32_t u[3] = {d.u_xy, d.u_xz, d.u_yz};
  w.attr_array("/grainpress/deformation", "u_xy_xz_yz", u, 3);
  const auto& segs = d.compaction.segments();
  std::vector<double> seg(2 * segs.size());
  for (std::size_t k = 0; k < segs.size(); ++k) {
    seg[2 * k] = segs[k].rate;
    seg[2 * k + 1] = segs[k].until_strain;
  }
  w.dataset("/grainpress/deformation/segments", seg, {segs.size(), 2});

  w.group("/grainpress/job");
  w.text("/grainpress/job/params", x.job_params);
  w.text("/grainpress/job/rng_state", x.rng_state);
  w.attr("/grainpress/job", "max_bond_strain", x.max_bond_strain);
  w.group("/grainpress/values");
  for (const auto& [name, value] : x.values) {
    if (name.empty() || name.find('/') != std::string::npos || name == ".")
      w.fail("value name '" + name + "' is empty or contains '/'");
    w.attr("/grainpress/values", name, value);
  }

  // last: the content checksum over all of the above
  w.attr<std::uint64_t>("/grainpress", "content_checksum", w.checksum, false);
}

Checkpoint read_file(Reader& r) {
  Checkpoint out;
  System& s = out.system;
  CheckpointExtra& x = out.extra;
  if (!r.exists("/h5md") || !r.exists("/particles/all/position/value") || !r.exists("/grainpress"))
    r.fail("not a grainpress checkpoint (no /h5md, /particles/all/position/value or /grainpress)");
  const auto fv = r.attr<std::int32_t>("/grainpress", "format_version");
  if (fv != format_version && fv != 1)
    r.fail("format version " + std::to_string(fv) + ", this build reads 1 and " + std::to_string(format_version));

  s.step = r.attr<std::int64_t>("/grainpress/clock", "step");
  s.time = r.attr<double>("/grainpress/clock", "time");
  s.step_origin = r.attr<std::int64_t>("/grainpress/clock", "step_origin");
  s.time_origin = r.attr<double>("/grainpress/clock", "time_origin");
  s.clock_dt = r.attr<double>("/grainpress/clock", "clock_dt");
  s.forces_current = r.attr<std::int32_t>("/grainpress/clock", "forces_current") != 0;
  s.box = box_from(r.attr_array<double>("/grainpress/box", "lo_l_tilt", 9));

  const std::int64_t n_local = r.attr<std::int64_t>("/grainpress/particles", "n_local");
  if (r.attr<std::int64_t>("/grainpress/particles", "n_ghost") != 0 || n_local < 0) r.fail("bad particle counts");
  const hsize_t n = hsize_t(n_local);
  Particles& p = s.particles;
  // positions first: their shape is checked before n sizes any allocation
  const auto pos = r.dataset<double>("/particles/all/position/value", {1, n, 3});
  p.resize(n);
  // The H5MD rows back to memory order: format 2 stores the row of each
  // memory index and the exact positions; format 1's rows were the memory
  // order and its positions the exact ones.
  std::vector<std::uint32_t> row_of(n);
  std::vector<double> exact;
  if (fv >= 2) {
    row_of = r.dataset<std::uint32_t>("/grainpress/particles/row_of", {n});
    std::vector<char> seen(n, 0);
    for (std::uint32_t row : row_of) {
      if (row >= n || seen[row]) r.fail("/grainpress/particles/row_of is not a permutation of the rows");
      seen[row] = 1;
    }
    exact = r.dataset<double>("/grainpress/particles/position", {n, 3});
  } else {
    std::iota(row_of.begin(), row_of.end(), std::uint32_t(0));
  }
  const std::vector<double>& px = fv >= 2 ? exact : pos;
  if (!px.empty()) std::memcpy(static_cast<void*>(p.x.data()), px.data(), px.size() * sizeof(double));
  if (fv >= 2)
    for (std::size_t k = 0; k < n; ++k) {
      // the two positions must be of one state, to the bit
      const Vec3 rel = relative_position(p.x[k], s.box.lo);
      if (std::memcmp(&rel, &pos[3 * std::size_t(row_of[k])], sizeof rel) != 0)
        r.fail("/particles/all/position/value and /grainpress/particles/position disagree at row " +
               std::to_string(row_of[k]));
    }
  auto gather_vec3s = [&](const std::string& name, std::vector<Vec3>& dst) {
    const auto v = r.dataset<double>(name, {1, n, 3});
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t row = row_of[k];
      dst[k] = {v[3 * row], v[3 * row + 1], v[3 * row + 2]};
    }
  };
  gather_vec3s("/particles/all/velocity/value", p.v);
  gather_vec3s("/particles/all/force/value", p.f);
  {
    const auto v = r.dataset<std::int32_t>("/particles/all/image/value", {1, n, 3});
    for (std::size_t k = 0; k < n; ++k)
      for (int c = 0; c < 3; ++c) p.image[k][c] = v[3 * std::size_t(row_of[k]) + c];
  }
  auto gather = [&](const auto& v, auto& dst) {
    for (std::size_t k = 0; k < n; ++k) dst[k] = v[row_of[k]];
  };
  gather(r.dataset<std::int64_t>("/particles/all/id", {n}), p.id);
  gather(r.dataset<std::int32_t>("/particles/all/species", {n}), p.type);
  gather(r.dataset<std::int32_t>("/particles/all/grain", {n}), p.grain);

  auto vec3s = [&](const std::vector<double>& v, std::vector<Vec3>& dst) {
    if (!v.empty()) std::memcpy(static_cast<void*>(dst.data()), v.data(), v.size() * sizeof(double));
  };
  const hsize_t nna = r.length("/grainpress/nonaffine");
  if (nna != 0 && nna != n)
    r.fail("/grainpress/nonaffine has " + std::to_string(nna) + " rows, expected 0 or " + std::to_string(n));
  s.nonaffine.resize(nna);
  vec3s(r.dataset<double>("/grainpress/nonaffine", {nna, 3}), s.nonaffine);
  // absent before issue 24 (and when not tracked): zero
  s.nonaffine_comp.assign(nna, Vec3{0, 0, 0});
  if (nna != 0 && r.exists("/grainpress/nonaffine_compensation")) {
    if (r.length("/grainpress/nonaffine_compensation") != nna)
      r.fail("/grainpress/nonaffine_compensation has " +
             std::to_string(r.length("/grainpress/nonaffine_compensation")) + " rows, expected " + std::to_string(nna));
    vec3s(r.dataset<double>("/grainpress/nonaffine_compensation", {nna, 3}), s.nonaffine_comp);
  }

  // bonds: global ids back to local indices, rows rebuilt by from_pairs
  const hsize_t nb = r.length("/connectivity/all_bonds");
  const auto ends = r.dataset<std::int64_t>("/connectivity/all_bonds", {nb, 2});
  const auto r0 = r.dataset<double>("/grainpress/bonds/r0", {nb});
  const auto e_p = r.dataset<double>("/grainpress/bonds/e_p", {nb});
  const auto activated = r.dataset<std::uint8_t>("/grainpress/bonds/activated", {nb});
  const auto rows = r.attr<std::int64_t>("/grainpress/bonds", "rows");
  if (rows != 0 || nb != 0) {
    if (rows != std::int64_t(n) + 1)
      r.fail("bond rows " + std::to_string(rows) + " do not match " + std::to_string(n) + " particles");
    std::unordered_map<std::int64_t, std::uint32_t> local;
    local.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
      if (!local.emplace(p.id[i], std::uint32_t(i)).second)
        r.fail("particle id " + std::to_string(p.id[i]) + " appears twice");
    std::vector<BondPair> pairs(nb);
    for (std::size_t b = 0; b < nb; ++b) {
      auto i = local.find(ends[2 * b]), j = local.find(ends[2 * b + 1]);
      if (i == local.end() || j == local.end())
        r.fail("bond " + std::to_string(b) + " names a particle id not in the file");
      pairs[b] = {i->second, j->second, r0[b], e_p[b], activated[b] != 0};
    }
    try {
      s.bonds = Bonds::from_pairs(n, pairs);
    } catch (const std::exception& e) {
      r.fail(std::string("bonds: ") + e.what());
    }
  }

  Model& md = s.model;
  for (const ModelParam& f : model_params) {
    const std::string name(f.name);
    switch (f.kind) {
      case ParamKind::number: md.*f.number = r.attr<double>("/grainpress/model", name.c_str()); break;
      case ParamKind::flag: md.*f.flag = r.attr<std::int32_t>("/grainpress/model", name.c_str()) != 0; break;
      case ParamKind::cap: {
        const auto cap = r.attr_strings("/grainpress/model", name.c_str());
        if (cap.size() != 1 || (cap[0] != "r0" && cap[0] != "r_eq"))
          r.fail("/grainpress/model@" + name + " must be 'r0' or 'r_eq'");
        md.*f.cap = cap[0] == "r0" ? PlasticCap::r0 : PlasticCap::r_eq;
        break;
      }
      case ParamKind::point: {
        const auto v = r.attr_array<double>("/grainpress/model", name.c_str(), 3);
        md.*f.point = {v[0], v[1], v[2]};
        break;
      }
    }
  }
  const auto names = r.attr_strings("/grainpress/effects", "names");
  if (names.size() != 1) r.fail("/grainpress/effects@names must be one string");
  try {
    s.effects = effects_from_names(split(names[0]));
  } catch (const std::exception& e) {
    r.fail(std::string("effects: ") + e.what());
  }

  ContactList& c = s.contacts;
  c.cutoff = r.attr<double>("/grainpress/contacts", "cutoff");
  c.skin = r.attr<double>("/grainpress/contacts", "skin");
  c.builds = r.attr<std::uint64_t>("/grainpress/contacts", "builds");
  c.box_ref = box_from(r.attr_array<double>("/grainpress/contacts", "box_ref", 9));
  const hsize_t no = r.length("/grainpress/contacts/offset");
  c.offset = r.dataset<std::uint32_t>("/grainpress/contacts/offset", {no});
  if (no != 0 && no != n + 1) r.fail("contact list rows do not match the particle count");
  const hsize_t m = r.length("/grainpress/contacts/partner");
  const auto cj = r.dataset<std::uint32_t>("/grainpress/contacts/partner", {m});
  const auto cimg = r.dataset<std::int8_t>("/grainpress/contacts/image", {m, 3});
  if (no != 0 && (c.offset.front() != 0 || c.offset.back() != m || !std::is_sorted(c.offset.begin(), c.offset.end())))
    r.fail("contact list offsets do not match its entries");
  c.entries.resize(m);
  for (std::size_t k = 0; k < m; ++k) {
    if (cj[k] >= n) r.fail("contact list names a particle index beyond the count");
    c.entries[k] = {cj[k], cimg[3 * k], cimg[3 * k + 1], cimg[3 * k + 2], 0};
  }
  const hsize_t ns = r.length("/grainpress/contacts/s_ref");
  const auto sref = r.dataset<double>("/grainpress/contacts/s_ref", {ns, 3});
  c.s_ref.resize(ns);
  vec3s(sref, c.s_ref);
  c.generation = ContactList::next_generation();  // rows of its own, for what is planned from them

  Deformation& d = x.deformation;
  d.reference = box_from(r.attr_array<double>("/grainpress/deformation", "reference", 9));
  d.t_reference = r.attr<double>("/grainpress/deformation", "t_reference");
  d.shear_rate_xy = r.attr<double>("/grainpress/deformation", "shear_rate_xy");
  d.shear_rate_xz = r.attr<double>("/grainpress/deformation", "shear_rate_xz");
  d.shear_rate_yz = r.attr<double>("/grainpress/deformation", "shear_rate_yz");
  const auto u = r.attr_array<std::int32_t>("/grainpress/deformation", "u_xy_xz_yz", 3);
  d.u_xy = u[0];
  d.u_xz = u[1];
  d.u_yz = u[2];
  const hsize_t nseg = r.length("/grainpress/deformation/segments");
  const auto seg = r.dataset<double>("/grainpress/deformation/segments", {nseg, 2});
  std::vector<RateSegment> segs(nseg);
  for (std::size_t k = 0; k < nseg; ++k) segs[k] = {seg[2 * k], seg[2 * k + 1]};
  try {
    d.compaction = segs.empty() ? StrainSchedule() : StrainSchedule(segs);
  } catch (const std::exception& e) {
    r.fail(std::string("strain schedule: ") + e.what());
  }

  x.job_params = r.text("/grainpress/job/params");
  x.rng_state = r.text("/grainpress/job/rng_state");
  x.max_bond_strain = r.attr<double>("/grainpress/job", "max_bond_strain");
  for (const std::string& name : r.attribute_names("/grainpress/values"))
    x.values[name] = r.attr<double>("/grainpress/values", name);

  const auto stored = r.attr_array<std::uint64_t>("/grainpress", "content_checksum", 1, false)[0];
  if (stored != r.checksum) r.fail("content checksum mismatch: the file is damaged");
  try {
    s.check();
  } catch (const std::exception& e) {
    r.fail(std::string("restored state is invalid: ") + e.what());
  }
  return out;
}

}  // namespace

std::filesystem::path temporary_path(const std::filesystem::path& path) {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0 || !*host) std::strcpy(host, "unknown");
  std::string h = host;
  for (char& c : h)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-') c = '_';  // no '.': the pid is after the last one
  std::filesystem::path tmp = path;
  tmp += ".tmp." + h + "." + std::to_string(::getpid());
  return tmp;
}

void write_checkpoint(const std::filesystem::path& path, const System& s, const CheckpointExtra& extra) {
  quiet_hdf5();
  const std::filesystem::path tmp = temporary_path(path);
  std::error_code ec;
  std::filesystem::remove(tmp, ec);
  try {
    {
      Writer w(tmp.string(), path.string());  // in memory: nothing on the disk yet
      write_file(w, s, extra);
      const auto [data, size] = w.finish();
      write_image(path, tmp, data, size);
    }
    std::filesystem::rename(tmp, path);
    const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
    fsync_path(dir, true, path.string());
  } catch (const std::filesystem::filesystem_error& e) {
    std::filesystem::remove(tmp, ec);
    throw CheckpointError("checkpoint '" + path.string() + "': " + e.what());
  } catch (const std::bad_alloc&) {
    std::filesystem::remove(tmp, ec);
    throw CheckpointError("checkpoint '" + path.string() + "': out of memory building the file");
  } catch (...) {
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

Checkpoint read_checkpoint(const std::filesystem::path& path) {
  quiet_hdf5();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw CheckpointError("checkpoint '" + path.string() + "': no such file");
  try {
    Reader r(path.string());
    return read_file(r);
  } catch (const std::bad_alloc&) {
    throw CheckpointError("checkpoint '" + path.string() + "': sizes beyond memory (damaged file?)");
  } catch (const std::length_error&) {
    throw CheckpointError("checkpoint '" + path.string() + "': sizes beyond memory (damaged file?)");
  }
}

}  // namespace gp::checkpoint
