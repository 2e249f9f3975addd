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

// Reads particles (ids, types, molecule ids as grain ids, positions as in the
// file, image flags, velocities if present), the box (orthogonal or
// triclinic, |tilt| <= half an edge) and the bonds; each bond's r0 is its
// length at load (minimum image), e_p = 0. Particles keep the file's order.
// Atom styles: named by the comment after "Atoms" (bond, molecular,
// bpm/sphere, full, atomic) or inferred from the column count (6/9: bond,
// 7/10: full, 8/11: bpm/sphere). Every particle must have the same mass; it
// becomes model.mass (Masses, or density pi/6 diameter^3 for bpm/sphere,
// whose one diameter becomes model.d and the contact cutoff; without either,
// m = 1). Sections with no use here (Angles, Pair Coeffs, ...) are skipped
// with their declared counts. The rest of the model and the effects are left
// default. Throws DataFileError "FILE:LINE: expected ..., got ..." for any
// malformed input.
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
