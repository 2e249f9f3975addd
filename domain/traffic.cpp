#include "domain/traffic.hpp"

#include <algorithm>

#include "core/system/system.hpp"

namespace gp {

std::vector<RankTraffic> count_traffic(const System& s, const ProcessorGrid& grid, double r_comm) {
  const std::size_t ranks = std::size_t(grid.ranks());
  std::vector<RankTraffic> t(ranks);
  std::vector<std::vector<int>> to(ranks), from(ranks);
  const SubBoxes sub(s.box, grid, r_comm);
  std::vector<int> dest;
  for (const Vec3& x : s.particles.x) {
    const int o = sub.owner(x);
    ++t[std::size_t(o)].owned;
    sub.ghost_ranks(x, dest);
    t[std::size_t(o)].ghost_sends += dest.size();
    for (int r : dest) {
      ++t[std::size_t(r)].ghosts;
      if (to[std::size_t(o)].empty() || to[std::size_t(o)].back() != r) to[std::size_t(o)].push_back(r);
      if (from[std::size_t(r)].empty() || from[std::size_t(r)].back() != o) from[std::size_t(r)].push_back(o);
    }
  }
  for (std::size_t r = 0; r < ranks; ++r) {
    for (auto* v : {&to[r], &from[r]}) {
      std::sort(v->begin(), v->end());
      v->erase(std::unique(v->begin(), v->end()), v->end());
    }
    t[r].send_to = int(to[r].size());
    t[r].recv_from = int(from[r].size());
  }
  return t;
}

}  // namespace gp
