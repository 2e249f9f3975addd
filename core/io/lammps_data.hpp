#pragma once
// LAMMPS data files (atom_style bond, molecular or bpm/sphere, with a Bonds
// section) in and out: how users bring their own configurations and how
// scene builders save theirs.
#include <stdexcept>
#include <string>

namespace gp {

struct System;

// A malformed file: the message names file, line and what was expected.
struct DataFileError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Reads particles (ids, types, molecule ids as grain ids, positions, image
// flags, velocities if present), the box (orthogonal or triclinic) and the
// bonds; each bond's r0 is its length at load (minimum image), e_p = 0.
// Particles keep the file's order; the model and effects are left default.
System read_lammps_data(const std::string& path);

// Writes atom_style bond (id molecule type x y z ix iy iz), Velocities and
// Bonds, floats with 17 significant digits so reading it back is exact
// (positions, velocities, tilts; edge lengths too when lo + L - lo == L, as
// for lo = 0, lo = -L/2 and any box read from a data file). Atoms are
// sorted by id, bonds by (id_i, id_j), all of bond type 1; masses are
// model.mass for every type. r0 and e_p are not part of the format: a
// reloaded system's bonds are rebuilt stress-free at their current length.
void write_lammps_data(const System& s, const std::string& path);

}  // namespace gp
