#pragma once
// The processor grid of a domain decomposition (no MPI in here): the box
// is cut into P x Q x R sub-boxes along its fractional coordinates, so a
// sub-box follows the box as it deforms. A grid fits a scene when every
// sub-box is at least the communication distance thick normal to its faces
// (a dimension cut once, P = 1, always fits): then a particle is a ghost
// only on the sub-boxes next to its own.
#include <array>
#include <string>

#include "core/state/box.hpp"

namespace gp {

struct System;

struct ProcessorGrid {
  std::array<int, 3> n{1, 1, 1};  // sub-boxes along a, b, c
  int ranks() const { return n[0] * n[1] * n[2]; }
  std::string text() const;  // "PxQxR"
  friend bool operator==(const ProcessorGrid&, const ProcessorGrid&) = default;
};

// "PxQxR" with positive integers; throws std::invalid_argument naming the text.
ProcessorGrid parse_grid(const std::string& text);

// The distance within which a particle must see the particles of its
// neighbours: the longest bond it has or the contact range, whichever is
// longer, plus the skin twice (the contact list's candidates reach d + skin
// at its build and may have drifted a skin closer since; a bond may grow by
// a skin before it is an error), units of d.
double communication_distance(const System& s);

// Why `grid` does not fit a box with that communication distance (empty
// when it fits).
std::string grid_misfit(const Box& box, double r_comm, const ProcessorGrid& grid);
// The most ranks any grid that fits can have.
int largest_rank_count(const Box& box, double r_comm);
// The grid of `ranks` sub-boxes with the least surface between them that
// fits (LAMMPS's `processors * * *`); throws std::runtime_error naming the
// largest rank count that fits when none does.
ProcessorGrid choose_grid(const Box& box, double r_comm, int ranks);

}  // namespace gp
