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

// What a file said beyond the System itself.
struct DataFileInfo {
  bool bond_history = false;  // r0 and e_p came from the Bonds lines' comments
};

// Reads particles (ids, types, molecule ids as grain ids, positions as in the
// file, image flags, velocities if present), the box (orthogonal or
// triclinic, |tilt| <= half an edge; an axis line's comment "# lx L" gives
// the edge to the bit, checked against hi - lo) and the bonds. A bond's
// history is its line's comment "# r0 e_p [activated]" (what
// write_lammps_data writes; r0 > 0, e_p > -1, the flag 0 or 1, without it
// activated = e_p != 0), on every Bonds line or on none; a file without it
// (LAMMPS's write_data, a hand-written file) gets r0 = each bond's length at
// load (minimum image) and e_p = 0, so its bonds start stress-free.
// Particles keep the file's order.
// Atom styles: named by the comment after "Atoms" (bond, molecular,
// bpm/sphere, full, atomic) or inferred from the column count (6/9: bond,
// 7/10: full, 8/11: bpm/sphere). Every particle must have the same mass; it
// becomes model.mass (Masses, or density pi/6 diameter^3 for bpm/sphere,
// whose one diameter becomes model.d and the contact cutoff; without either,
// m = 1). Sections with no use here (Angles, Pair Coeffs, ...) are skipped
// with their declared counts. The rest of the model and the effects are left
// default. Throws DataFileError "FILE:LINE: expected ..., got ..." for any
// malformed input, a malformed history or edge comment included.
System read_lammps_data(const std::string& path, DataFileInfo* info = nullptr);

// Writes atom_style bond (id molecule type x y z ix iy iz), Velocities and
// Bonds, floats with 17 significant digits so reading it back is exact:
// positions, velocities, tilts, the edges (each axis line's "# lx L"), and
// each bond's r0, e_p and activation flag (its line's "# r0 e_p activated",
// a comment LAMMPS, MDAnalysis and ASE skip). Atoms are sorted by id, bonds
// by (id_i, id_j), all of bond type 1; masses are model.mass for every type.
// Writes `path` in place; throws DataFileError naming the file and the cause
// (io_error_text) if it cannot be written.
void write_lammps_data(const System& s, const std::string& path);

}  // namespace gp
