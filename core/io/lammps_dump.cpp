// LAMMPS text dumps, one frame per call, in the layout LAMMPS's `dump custom`
// writes and OVITO reads:
//   ITEM: TIMESTEP / ITEM: NUMBER OF ATOMS / ITEM: BOX BOUNDS pp pp pp
//   (triclinic: BOX BOUNDS xy xz yz pp pp pp, with the bounding box of the
//   tilted cell as lo/hi, as LAMMPS writes it) / ITEM: ATOMS ...
// Positions are wrapped into the cell, with the image flags beside them, so
// unwrapped positions are recoverable exactly; rows are sorted by id so
// frames of a spatially reordered system compare line by line.
// Provenance: the TIMESTEP line ends in "# grainpress <version_string()>".
// Readers match that line by its start (LAMMPS's read_dump and rerun, OVITO,
// tools/grainpress_analysis/dump.py), by substring (ASE) or skip it unread
// (MDAnalysis); a line added anywhere would shift the readers that count lines.
#include "core/io/lammps_dump.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "core/io/io_error.hpp"
#include "core/io/lammps_data.hpp"
#include "core/measure/excess_strain.hpp"
#include "core/system/system.hpp"
#include "core/version.hpp"

namespace gp {

namespace {

// %.17g: enough digits that every double reads back to the same bits.
void put(std::string& out, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  out += buf;
}

void put(std::string& out, int v) { out += std::to_string(v); }

// One line of a box's bounds: the numbers, a space between them.
void put_line(std::string& out, std::initializer_list<double> v) {
  const char* space = "";
  for (double x : v) {
    out += space;
    put(out, x);
    space = " ";
  }
  out += '\n';
}

// Three columns of an atom's row (a Vec3 or the image flags), each after a space.
template <class Three>
void put_columns(std::string& out, const Three& v) {
  for (int k = 0; k < 3; ++k) {
    out += ' ';
    put(out, v[k]);
  }
}

}  // namespace

void write_lammps_dump(const System& s, std::ostream& out) {
  const Particles& p = s.particles;
  const Box& b = s.box;
  const std::size_t n = p.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return p.id[i] < p.id[j]; });
  const std::vector<double> excess = per_particle_excess_strain(s);

  std::string t;
  t.reserve(256 + n * 200);
  t += "ITEM: TIMESTEP # grainpress " + version_string() + "\n" + std::to_string(s.step) + "\nITEM: NUMBER OF ATOMS\n" +
       std::to_string(n) + "\n";
  const double xhi = b.lo.x + b.lx, yhi = b.lo.y + b.ly, zhi = b.lo.z + b.lz;
  if (b.orthogonal()) {
    t += "ITEM: BOX BOUNDS pp pp pp\n";
    put_line(t, {b.lo.x, xhi});
    put_line(t, {b.lo.y, yhi});
    put_line(t, {b.lo.z, zhi});
  } else {
    // LAMMPS's convention: x bounds enclose all four x-extents of the tilted cell.
    const double xmin = std::min({0.0, b.xy, b.xz, b.xy + b.xz});
    const double xmax = std::max({0.0, b.xy, b.xz, b.xy + b.xz});
    const double ymin = std::min(0.0, b.yz), ymax = std::max(0.0, b.yz);
    t += "ITEM: BOX BOUNDS xy xz yz pp pp pp\n";
    put_line(t, {b.lo.x + xmin, xhi + xmax, b.xy});
    put_line(t, {b.lo.y + ymin, yhi + ymax, b.xz});
    put_line(t, {b.lo.z, zhi, b.yz});
  }
  t += "ITEM: ATOMS id type mol x y z ix iy iz vx vy vz fx fy fz excess\n";
  for (std::size_t i : order) {
    Vec3 x = p.x[i];
    std::array<int, 3> im = p.image[i];
    b.wrap(x, im);  // leaves positions inside the cell bit for bit
    t += std::to_string(p.id[i]) + ' ' + std::to_string(p.type[i]) + ' ' + std::to_string(p.grain[i]);
    put_columns(t, x);
    put_columns(t, im);
    put_columns(t, p.v[i]);
    put_columns(t, p.f[i]);
    t += ' ';
    put(t, excess[i]);
    t += '\n';
  }
  out << t;
}

namespace {

// Writes all of `t` to fd; returns 0 or the errno of the failure.
int write_all(int fd, const std::string& t) {
  std::size_t done = 0;
  while (done < t.size()) {
    const ssize_t k = ::write(fd, t.data() + done, t.size() - done);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return k < 0 ? errno : EIO;
    done += std::size_t(k);
  }
  return 0;
}

}  // namespace

void write_lammps_dump(const System& s, const std::string& path, bool append) {
  std::ostringstream text;
  write_lammps_dump(s, text);
  const std::string t = std::move(text).str();
  auto fail = [&](const std::string& what, int err) {
    throw DataFileError(path + ": " + what + ": " + io_error_text(err));
  };
  if (append) {
    // a frame that cannot be written whole is cut off again: the file keeps its earlier frames
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) fail("cannot open the dump file for writing", errno);
    const off_t before = ::lseek(fd, 0, SEEK_END);
    int err = before < 0 ? errno : write_all(fd, t);
    if (err != 0 && before >= 0 && ::ftruncate(fd, before) != 0) err = errno;
    if (::close(fd) != 0 && err == 0) err = errno;
    if (err != 0) fail("writing the dump file failed", err);
    return;
  }
  // a new file: written beside it, then renamed, so `path` is the old file or the complete new one
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot create " + tmp + " for the dump", errno);
  int err = write_all(fd, t);
  if (err == 0 && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err == 0 && ::rename(tmp.c_str(), path.c_str()) != 0) err = errno;
  if (err != 0) {
    ::unlink(tmp.c_str());
    fail("writing the dump file failed", err);
  }
}

}  // namespace gp
