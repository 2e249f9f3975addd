#pragma once
// LAMMPS dump text files that OVITO opens: one frame per call, columns
// id type mol x y z ix iy iz vx vy vz fx fy fz excess (x wrapped into the
// cell, ix iy iz its image flags), sorted by id, floats with 17 significant
// digits so a dump round-trips exactly. Throws DataFileError naming the file
// and the cause (io_error_text) if the file cannot be written: a new file is
// written beside `path` ("<path>.tmp.<pid>") and renamed, so `path` is the
// old file or the complete new one; a frame appended is cut off again if it
// cannot be written whole.
#include <ostream>
#include <string>

namespace gp {

struct System;

// `excess` is each particle's average bond excess strain above eps_p (paper Fig. 2).
void write_lammps_dump(const System& s, std::ostream& out);
void write_lammps_dump(const System& s, const std::string& path, bool append = false);

}  // namespace gp
