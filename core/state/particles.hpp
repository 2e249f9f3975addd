#pragma once
// Particles as structure of arrays: one contiguous array per attribute.
//
// Local particles come first, [0, n_local); ghosts (a rank's copies of its
// neighbours' particles under the MPI domain decomposition, domain/)
// follow at the tail. Every particle has a global id
// that survives reordering and is what files and checkpoints speak of.
#include <array>
#include <cstdint>
#include <vector>

#include "core/state/vec3.hpp"

namespace gp {

struct Particles {
  std::vector<std::int64_t> id;           // global id (LAMMPS atom id), 1-based in files
  std::vector<std::int32_t> type;         // LAMMPS atom type
  std::vector<std::int32_t> grain;        // grain (LAMMPS molecule) id, 0 = no grain
  std::vector<Vec3> x;                    // position, wrapped into the box at neighbour rebuilds
  std::vector<Vec3> v;                    // velocity
  std::vector<Vec3> f;                    // force of the last force call
  std::vector<std::array<int, 3>> image;  // periods removed by wrapping (unwrapped = x + h image)

  std::size_t n_local = 0;
  std::size_t n_ghost = 0;  // ghosts after the locals: a rank's part of a decomposed system only (domain/)

  std::size_t size() const { return n_local; }

  void resize(std::size_t n) {
    id.resize(n);
    type.resize(n, 1);
    grain.resize(n, 0);
    x.resize(n);
    v.resize(n);
    f.resize(n);
    image.resize(n, {0, 0, 0});
    n_local = n;
  }
  void add(std::int64_t gid, const Vec3& pos, std::int32_t grain_id = 0, std::int32_t t = 1) {
    id.push_back(gid);
    type.push_back(t);
    grain.push_back(grain_id);
    x.push_back(pos);
    v.push_back({});
    f.push_back({});
    image.push_back({0, 0, 0});
    ++n_local;
  }
  // Applies a permutation: new index k holds old particle order[k].
  void permute(const std::vector<std::size_t>& order);
};

}  // namespace gp
