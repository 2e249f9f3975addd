#pragma once
// One system over the ranks of an MPI communicator: spatial domain
// decomposition behind the backend seam (core/backend/backend.hpp), with
// the bits of one process for positions, velocities, forces and e_p
// whatever the number of ranks, and the same force tallies.
//
// Ownership. The box is cut into a processor grid of sub-boxes along its
// fractional coordinates (domain/grid.hpp); a rank owns the particles whose
// fractional position (modulo the periods) lies in its sub-box, so a
// sub-box follows the box through any affine deformation. Each rank holds
// its owned particles first, in increasing key, then its ghosts: copies of
// the particles within the communication distance of its faces, at most
// one copy of each (a particle seen through several periodic images is
// still one ghost).
//
// Images. A ghost carries its owner's position as it is, never shifted by
// a period: a bond's displacement is then the minimum image of x_j - x_i
// and a contact's (x_j - x_i) + h n with the entry's image n, computed from
// the very doubles the one-process code uses, so every term has its bits.
//
// Order. A particle's key is its index in the one-process system handed to
// the backend (after System::sort_spatially, what jobs run); bond rows keep
// their entries in that system's order (sorted by partner key) and a
// contact row is sorted by (partner key, image) as ContactList sorts it by
// (partner index, image). Each owned particle so sums the same terms in the
// same order as in one process (reference kernels, core/forces: each bond
// in both its particles' rows, no reverse communication).
//
// Communication. Every step, after the first half kick and drift, each
// rank sends its neighbours the positions and velocities of the particles
// they hold as ghosts (forward communication; the damping reads the
// half-step velocities). At every contact-list build (the rebuild decision
// is the one-process one: the largest displacement over all ranks, a max,
// exact), positions are wrapped, particles that left their sub-box migrate
// to their new owner with their bond rows (r0, e_p, activated), the ghosts
// are chosen afresh and the contact rows built from the same cell grid as
// one process (core/neighbor/cell_grid.hpp). Migration and ghosts go to
// the adjacent sub-boxes' ranks alone (point-to-point messages, in the
// order an all-to-all would give); only when a particle's new owner is not
// adjacent, which a box flip makes (it moves fractional coordinates by a
// period's share), does that build's migration run as an all-to-all over
// the communicator (one reduction decides, the same on every rank). A box
// flip invalidates the list and so migrates. A bond whose partner is no longer within the
// communication distance at a build is an error naming the bond.
//
// Each call begins from the whole system (every rank holds it) and ends by
// gathering it back to every rank, so a caller sees one ordinary System
// between calls; within a call only ghosts move between ranks. Errors are
// agreed on by all ranks (each throws the same message), never a hang.
//
// Tallies: each rank's force call leaves its owned particles' terms in
// exact sums (reference_force_sums, core/forces/forces.hpp), whose flat
// forms are added limb by limb over the ranks (MPI_Allreduce, MPI_INT64_T,
// MPI_SUM: integers, exact in any order) and rounded once, so energies,
// virial and counts are one process's bits for any rank count; the
// largest bond strain is a maximum. What a caller computes from the
// gathered system (the kinetic tensor of a thermo row, measurements) is
// one process's by construction.
//
// The grid: a given one is checked at every call and contact-list build
// (a box compacted until its sub-boxes are thinner than the communication
// distance stops with DomainError); a chosen one is chosen afresh at every
// call and, within a run, between two steps whenever the least-surface
// grid of the box as it is then is another (the system is gathered and
// distributed again: a call boundary, which the bits do not see), so it
// follows a box sheared or compacted out of its shape. Under isotropic
// compaction alone the least-surface grid never changes before none of
// the rank count fits (the same widths' ratios): such a run stops.
//
// Not yet (issue 22's later items): the whole system is still held by
// every rank between calls and gathered at the end of each (measurements,
// dumps and checkpoints read it as one process's), so memory and the
// per-call cost are O(N) per rank; phi's Monte Carlo points are split over
// a group's ranks (integer counts added: count_phi), but every rank still
// builds the hulls of the whole system, and the bond-strain statistics are
// one rank's; checkpoints are not written or read in parallel (parallel
// HDF5: today the group's leader writes the gathered system, an ordinary
// checkpoint any rank count resumes); the CPU layer's fast path (half bond
// list, fused and folded steps) under decomposition: a rank runs the
// reference kernels.
#include <mpi.h>

#include <cstdint>
#include <optional>
#include <stdexcept>

#include "core/backend/backend.hpp"
#include "domain/grid.hpp"

namespace gp {

// An error every rank of the decomposition meets alike and reports with
// the same message (a refused grid, a bond that outgrew the communication
// distance): a caller may stop all ranks cleanly instead of aborting.
class DomainError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What the last call on a system did, for tests and benchmarks.
struct DomainStats {
  ProcessorGrid grid;
  double r_comm = 0.0;               // communication distance, d
  std::size_t owned = 0;             // this rank's particles at the end of the call
  std::size_t ghosts = 0;            // this rank's ghosts at the end of the call
  std::uint64_t builds = 0;          // contact-list builds (each with migration) in the call
  std::uint64_t arrived = 0;         // particles this rank received by migration in the call
  std::uint64_t forward_bytes = 0;   // bytes this rank sent by forward communication in the call
  std::uint64_t far_migrations = 0;  // builds whose migration went beyond the neighbours (all-to-all)
};

class DomainBackend final : public Backend {
 public:
  // The grid: as given (checked to fit), else chosen for each call from the
  // box and the communicator's size (choose_grid).
  explicit DomainBackend(MPI_Comm comm, std::optional<ProcessorGrid> grid = std::nullopt);

  std::string_view name() const override { return "domain"; }
  ForceTally forces(System& s, bool tally) const override;
  void setup(System& s, Integrator& integ) const override;
  ForceTally step(System& s, Integrator& integ, bool tally) const override;
  ForceTally run(System& s, Integrator& integ, std::int64_t steps, const ExplosionGuard* guard) const override;

  // The grid a call on `s` would use; throws DomainError when it does
  // not fit (grid_misfit) or is not of the communicator's size.
  ProcessorGrid grid_for(const System& s) const;
  MPI_Comm comm() const { return comm_; }

 private:
  MPI_Comm comm_;
  std::optional<ProcessorGrid> grid_;
};

// The statistics of the last call of a DomainBackend on `s` (null if none).
const DomainStats* domain_stats(const System& s);

}  // namespace gp
