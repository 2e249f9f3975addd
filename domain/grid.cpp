#include "domain/grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "core/system/system.hpp"

namespace gp {

std::string ProcessorGrid::text() const {
  return std::to_string(n[0]) + "x" + std::to_string(n[1]) + "x" + std::to_string(n[2]);
}

std::vector<int> ProcessorGrid::adjacent_ranks(int rank) const {
  const int c[3] = {rank % n[0], (rank / n[0]) % n[1], rank / (n[0] * n[1])};
  std::vector<int> out;
  for (int a = -1; a <= 1; ++a)
    for (int b = -1; b <= 1; ++b)
      for (int e = -1; e <= 1; ++e) {
        const int d[3] = {a, b, e};
        int cc[3];
        for (int k = 0; k < 3; ++k) cc[k] = (c[k] + d[k] + n[k]) % n[k];
        const int r = rank_of(cc);
        if (r != rank) out.push_back(r);
      }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

ProcessorGrid parse_grid(const std::string& text) {
  ProcessorGrid g;
  std::size_t at = 0;
  for (int k = 0; k < 3; ++k) {
    std::size_t end = k < 2 ? text.find('x', at) : text.size();
    if (end == std::string::npos) end = text.size();
    const std::string part = text.substr(at, end - at);
    const bool digits = !part.empty() && part.size() <= 6 && part.find_first_not_of("0123456789") == std::string::npos;
    if (!digits || std::stoi(part) < 1 || (k < 2 && end == text.size()))
      throw std::invalid_argument("grid '" + text + "': expected PxQxR with positive integers, e.g. 2x2x1");
    g.n[k] = std::stoi(part);
    at = end + 1;
  }
  return g;
}

double communication_distance(const System& s) {
  double longest = 0.0;
  const Particles& p = s.particles;
  for (std::size_t i = 0; i < p.size() && !s.bonds.empty(); ++i)
    for (std::size_t k = s.bonds.row_begin(i); k < s.bonds.row_end(i); ++k)
      longest = std::max(longest, norm(s.box.minimum_image(p.x[s.bonds.partner[k]] - p.x[i])));
  const double contact = s.effects.contacts ? s.model.d : 0.0;
  return std::max(longest, contact) + 2.0 * s.contacts.skin;
}

namespace {
bool fits(const std::array<double, 3>& w, double r_comm, int n, int k) { return n == 1 || w[k] / n >= r_comm; }
}  // namespace

std::string grid_misfit(const Box& box, double r_comm, const ProcessorGrid& grid) {
  const auto w = box.perpendicular_widths();
  for (int k = 0; k < 3; ++k)
    if (!fits(w, r_comm, grid.n[k], k)) {
      std::ostringstream o;
      o << "grid " << grid.text() << " is too fine for this scene: its sub-boxes are " << w[k] / grid.n[k]
        << " d thick along "
        << "abc"[k] << ", thinner than the communication distance " << r_comm << " d (box widths " << w[0] << " x "
        << w[1] << " x " << w[2] << " d); at most " << largest_rank_count(box, r_comm) << " ranks fit this scene";
      return o.str();
    }
  return {};
}

int largest_rank_count(const Box& box, double r_comm) {
  const auto w = box.perpendicular_widths();
  long long total = 1;
  for (int k = 0; k < 3; ++k) {
    int n = std::max(1, int(std::min(1e6, std::floor(w[k] / r_comm))));
    while (n > 1 && !fits(w, r_comm, n, k)) --n;  // round-off of the floor
    total *= n;
  }
  return int(std::min<long long>(total, std::numeric_limits<int>::max()));
}

namespace {
// The least-surface grid of `ranks` that fits, if one does.
bool least_surface_grid(const std::array<double, 3>& w, double r_comm, int ranks, ProcessorGrid& best);
}  // namespace

ProcessorGrid choose_grid(const Box& box, double r_comm, int ranks) {
  if (ranks < 1) throw std::invalid_argument("choose_grid: the rank count must be positive");
  const auto w = box.perpendicular_widths();
  ProcessorGrid best;
  if (least_surface_grid(w, r_comm, ranks, best)) return best;
  std::ostringstream o;
  o << "no grid of " << ranks << " ranks fits this scene: sub-boxes must be at least the communication distance "
    << r_comm << " d thick (box widths " << w[0] << " x " << w[1] << " x " << w[2] << " d); at most "
    << largest_rank_count(box, r_comm) << " ranks fit";
  // a count that factors badly (a prime, or a power of two against a cube's
  // edge) may lie below that largest one: name the nearest count below it that fits
  for (int fewer = ranks - 1, tries = 0; fewer >= 1 && tries < 10000; --fewer, ++tries)
    if (least_surface_grid(w, r_comm, fewer, best)) {
      o << "; the most ranks up to " << ranks << " that fit: " << fewer << " (grid " << best.text() << ")";
      break;
    }
  throw std::runtime_error(o.str());
}

namespace {
bool least_surface_grid(const std::array<double, 3>& w, double r_comm, int ranks, ProcessorGrid& out) {
  ProcessorGrid best;
  double best_surface = std::numeric_limits<double>::infinity();
  // thinner sub-boxes never fit where thicker ones do not: stop there
  for (int px = 1; px <= ranks && fits(w, r_comm, px, 0); ++px) {
    if (ranks % px) continue;
    for (int py = 1; py <= ranks / px && fits(w, r_comm, py, 1); ++py) {
      if ((ranks / px) % py) continue;
      const int pz = ranks / px / py;
      if (!fits(w, r_comm, px, 0) || !fits(w, r_comm, py, 1) || !fits(w, r_comm, pz, 2)) continue;
      // the faces of one sub-box (the surface its ghosts cross)
      const double a = w[0] / px, b = w[1] / py, c = w[2] / pz;
      const double surface = a * b + a * c + b * c;
      if (surface < best_surface * (1 - 1e-12)) {
        best_surface = surface;
        best.n = {px, py, pz};
      }
    }
  }
  if (!std::isfinite(best_surface)) return false;
  out = best;
  return true;
}
}  // namespace

SubBoxes::SubBoxes(const Box& box, const ProcessorGrid& grid, double r_comm) : box_(box), grid_(grid) {
  const auto w = box.perpendicular_widths();
  // a hair wider than the distance, so that no particle at it is missed by round-off
  for (int k = 0; k < 3; ++k) delta_[k] = r_comm * grid.n[k] / w[k] * (1 + 1e-9) + 1e-12;
}

void SubBoxes::cell_of(const Vec3& x, int c[3], double frac[3]) const {
  const Vec3 s = box_.to_fractional(x);
  for (int k = 0; k < 3; ++k) {
    const double u = s[k] - std::floor(s[k]);
    const double t = u * grid_.n[k];
    c[k] = std::clamp(int(std::floor(t)), 0, grid_.n[k] - 1);
    frac[k] = t - c[k];
  }
}

int SubBoxes::owner(const Vec3& x) const {
  int c[3];
  double f[3];
  cell_of(x, c, f);
  return rank_of(c);
}

void SubBoxes::ghost_ranks(const Vec3& x, std::vector<int>& out) const {
  int c[3];
  double f[3];
  cell_of(x, c, f);
  const int self = rank_of(c);
  int cand[3][3], nc[3];
  for (int k = 0; k < 3; ++k) {
    const int n = grid_.n[k];
    nc[k] = 0;
    cand[k][nc[k]++] = c[k];
    if (n == 1) continue;
    if (f[k] < delta_[k]) cand[k][nc[k]++] = (c[k] + n - 1) % n;
    if (f[k] > 1.0 - delta_[k]) cand[k][nc[k]++] = (c[k] + 1) % n;
  }
  out.clear();
  for (int a = 0; a < nc[0]; ++a)
    for (int b = 0; b < nc[1]; ++b)
      for (int e = 0; e < nc[2]; ++e) {
        const int cc[3] = {cand[0][a], cand[1][b], cand[2][e]};
        const int r = rank_of(cc);
        if (r != self) out.push_back(r);
      }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

}  // namespace gp
