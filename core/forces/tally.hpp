#pragma once
// What a force call adds up besides the forces: energies per term, the pair
// virial and counts. Every term (a bond's or contact's half per row visit,
// a particle's wall energy) goes into an exact sum (exact_sum.hpp), so the
// totals are the correctly rounded sums of the same terms whatever order
// the particles are stored in, however many threads share the call and
// however the particles are split over processes.
#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "core/forces/exact_sum.hpp"
#include "core/state/vec3.hpp"

namespace gp {

// The totals of one force call.
struct ForceTally {
  double e_bond = 0.0;                // elastic energy of bonds, units k d^2
  double e_contact = 0.0;             // energy of contacts (harmonic + cubic)
  double e_wall = 0.0;                // energy of the spherical wall
  Sym6 virial;                        // sum over pairs of r_ij (x) f_ij, units k d^2
  std::uint64_t contact_entries = 0;  // 2 x pairs closer than d
  std::uint64_t yield_entries = 0;    // 2 x bonds whose e_p moved in this call
  double max_bond_strain = 0.0;       // largest |r - r0|/r0 of the call (System::watch_bond_strain only)

  std::uint64_t contacts() const { return contact_entries / 2; }
};

// What the force kernels add their terms to: one per thread (or process),
// merged in any order.
struct TallySums {
  ExactSum e_bond, e_contact, e_wall;
  ExactSym6 virial;
  std::uint64_t contact_entries = 0;
  std::uint64_t yield_entries = 0;
  double max_bond_strain = 0.0;

  void merge(const TallySums& o) {
    e_bond.merge(o.e_bond);
    e_contact.merge(o.e_contact);
    e_wall.merge(o.e_wall);
    virial.merge(o.virial);
    contact_entries += o.contact_entries;
    yield_entries += o.yield_entries;
    max_bond_strain = std::max(max_bond_strain, o.max_bond_strain);
  }
  ForceTally value() const {
    ForceTally t;
    t.e_bond = e_bond.value();
    t.e_contact = e_contact.value();
    t.e_wall = e_wall.value();
    t.virial = virial.value();
    t.contact_entries = contact_entries;
    t.yield_entries = yield_entries;
    t.max_bond_strain = max_bond_strain;
    return t;
  }

  // The flat form for a sum over processes (MPI_INT64_T, MPI_SUM): the
  // sums, then the two counts. max_bond_strain is not in it: it reduces
  // with a maximum (MPI_DOUBLE, MPI_MAX).
  static constexpr std::size_t flat_words = 3 * ExactSum::flat_words + ExactSym6::flat_words + 2;
  void to_flat(std::int64_t* out) const {
    e_bond.to_flat(out);
    e_contact.to_flat(out + ExactSum::flat_words);
    e_wall.to_flat(out + 2 * ExactSum::flat_words);
    virial.to_flat(out + 3 * ExactSum::flat_words);
    std::int64_t* c = out + 3 * ExactSum::flat_words + ExactSym6::flat_words;
    c[0] = std::int64_t(contact_entries);
    c[1] = std::int64_t(yield_entries);
  }
  // A sum of to_flat arrays; max_bond_strain is left 0.
  static TallySums from_flat(const std::int64_t* in) {
    TallySums t;
    t.e_bond = ExactSum::from_flat(in);
    t.e_contact = ExactSum::from_flat(in + ExactSum::flat_words);
    t.e_wall = ExactSum::from_flat(in + 2 * ExactSum::flat_words);
    t.virial = ExactSym6::from_flat(in + 3 * ExactSum::flat_words);
    const std::int64_t* c = in + 3 * ExactSum::flat_words + ExactSym6::flat_words;
    t.contact_entries = std::uint64_t(c[0]);
    t.yield_entries = std::uint64_t(c[1]);
    return t;
  }
};

}  // namespace gp
