#pragma once
// The processor grid of a domain decomposition (no MPI in here): the box
// is cut into P x Q x R sub-boxes along its fractional coordinates, so a
// sub-box follows the box as it deforms. A grid fits a scene when every
// sub-box is at least the communication distance thick normal to its faces
// (a dimension cut once, P = 1, always fits): then a particle is a ghost
// only on the sub-boxes next to its own.
#include <array>
#include <string>
#include <vector>

#include "core/state/box.hpp"

namespace gp {

struct System;

struct ProcessorGrid {
  std::array<int, 3> n{1, 1, 1};  // sub-boxes along a, b, c
  int ranks() const { return n[0] * n[1] * n[2]; }
  std::string text() const;  // "PxQxR"
  // The ranks whose sub-boxes touch `rank`'s, periods included (sorted,
  // each once, not `rank`): every rank a ghost of its particles can go to,
  // and every new owner of a particle that moved less than a sub-box. A
  // rank is (c * Q + b) * P + a for the sub-box (a, b, c).
  std::vector<int> adjacent_ranks(int rank) const;
  int rank_of(const int c[3]) const { return (c[2] * n[1] + c[1]) * n[0] + c[0]; }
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

// Which rank owns a position and which others hold it as a ghost, for one
// box, grid and communication distance: the one definition the
// decomposition runs (domain/decomposition.cpp) and its communication is
// counted by without running it (domain/traffic.hpp); ranks numbered as
// ProcessorGrid::adjacent_ranks numbers them.
class SubBoxes {
 public:
  SubBoxes(const Box& box, const ProcessorGrid& grid, double r_comm);
  // the rank whose sub-box holds x in fractional coordinates, modulo the periods
  int owner(const Vec3& x) const;
  // the ranks other than x's owner whose sub-box is within the
  // communication distance of x (sorted, each once), into `out`
  void ghost_ranks(const Vec3& x, std::vector<int>& out) const;

 private:
  void cell_of(const Vec3& x, int c[3], double frac[3]) const;
  int rank_of(const int c[3]) const { return grid_.rank_of(c); }
  Box box_;
  ProcessorGrid grid_;
  double delta_[3];  // the communication distance in each sub-box's fractional width
};

}  // namespace gp
