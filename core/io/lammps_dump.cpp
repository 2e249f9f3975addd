// LAMMPS text dumps, one frame per call, in the layout LAMMPS's `dump custom`
// writes and OVITO reads:
//   ITEM: TIMESTEP / ITEM: NUMBER OF ATOMS / ITEM: BOX BOUNDS pp pp pp
//   (triclinic: BOX BOUNDS xy xz yz pp pp pp, with the bounding box of the
//   tilted cell as lo/hi, as LAMMPS writes it) / ITEM: ATOMS ...
// Positions are wrapped into the cell, with the image flags beside them, so
// unwrapped positions are recoverable exactly; rows are sorted by id so
// frames of a spatially reordered system compare line by line.
#include "core/io/lammps_dump.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "core/io/lammps_data.hpp"
#include "core/measure/excess_strain.hpp"
#include "core/state/system.hpp"

namespace gp {

namespace {

// %.17g: enough digits that every double reads back to the same bits.
void put(std::string& out, double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  out += buf;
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
  t += "ITEM: TIMESTEP\n" + std::to_string(s.step) + "\nITEM: NUMBER OF ATOMS\n" + std::to_string(n) + "\n";
  const double xhi = b.lo.x + b.lx, yhi = b.lo.y + b.ly, zhi = b.lo.z + b.lz;
  if (b.orthogonal()) {
    t += "ITEM: BOX BOUNDS pp pp pp\n";
    put(t, b.lo.x); t += ' '; put(t, xhi); t += '\n';
    put(t, b.lo.y); t += ' '; put(t, yhi); t += '\n';
    put(t, b.lo.z); t += ' '; put(t, zhi); t += '\n';
  } else {
    // LAMMPS's convention: x bounds enclose all four x-extents of the tilted cell.
    const double xmin = std::min({0.0, b.xy, b.xz, b.xy + b.xz});
    const double xmax = std::max({0.0, b.xy, b.xz, b.xy + b.xz});
    const double ymin = std::min(0.0, b.yz), ymax = std::max(0.0, b.yz);
    t += "ITEM: BOX BOUNDS xy xz yz pp pp pp\n";
    put(t, b.lo.x + xmin); t += ' '; put(t, xhi + xmax); t += ' '; put(t, b.xy); t += '\n';
    put(t, b.lo.y + ymin); t += ' '; put(t, yhi + ymax); t += ' '; put(t, b.xz); t += '\n';
    put(t, b.lo.z); t += ' '; put(t, zhi); t += ' '; put(t, b.yz); t += '\n';
  }
  t += "ITEM: ATOMS id type mol x y z ix iy iz vx vy vz fx fy fz excess\n";
  for (std::size_t i : order) {
    Vec3 x = p.x[i];
    std::array<int, 3> im = p.image[i];
    b.wrap(x, im);  // leaves positions inside the cell bit for bit
    t += std::to_string(p.id[i]) + ' ' + std::to_string(p.type[i]) + ' ' + std::to_string(p.grain[i]);
    for (int k = 0; k < 3; ++k) { t += ' '; put(t, x[k]); }
    for (int k = 0; k < 3; ++k) { t += ' '; t += std::to_string(im[k]); }
    for (int k = 0; k < 3; ++k) { t += ' '; put(t, p.v[i][k]); }
    for (int k = 0; k < 3; ++k) { t += ' '; put(t, p.f[i][k]); }
    t += ' ';
    put(t, excess[i]);
    t += '\n';
  }
  out << t;
}

void write_lammps_dump(const System& s, const std::string& path, bool append) {
  std::ofstream out(path, append ? std::ios::app : std::ios::trunc);
  if (!out) throw DataFileError(path + ": cannot open the dump file for writing");
  write_lammps_dump(s, out);
  out.flush();
  if (!out) throw DataFileError(path + ": writing the dump file failed");
}

}  // namespace gp
