#include "core/measure/thermo.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/forces/exact_sum.hpp"
#include "core/forces/forces.hpp"
#include "core/state/parallel.hpp"
#include "core/system/system.hpp"

namespace gp {

Sym6 kinetic_tensor(const System& s) {
  const std::size_t n = s.size();
  // each particle's m v (x) v into an exact sum per thread: the same total
  // for any thread count, memory order or split of the particles
  std::vector<ExactSym6> sums(static_cast<std::size_t>(omp_get_max_threads()));
#pragma omp parallel if (n >= parallel_min_particles)
  {
    ExactSym6& c = sums[std::size_t(omp_get_thread_num())];
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) c.add_outer(s.particles.v[i], s.particles.v[i], s.model.mass);
  }
  for (std::size_t k = 1; k < sums.size(); ++k) sums[0].merge(sums[k]);
  return sums[0].value();
}

double max_bond_strain(const System& s) {
  const Bonds& b = s.bonds;
  if (b.empty()) return 0.0;
  const std::size_t n = s.size();
  const Box& box = s.box;
  double mx = 0.0;
#pragma omp parallel for reduction(max : mx) schedule(static) if (n >= parallel_min_particles)
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = b.row_begin(i); k < b.row_end(i); ++k) {
      const double r = norm(box.minimum_image(s.particles.x[b.partner[k]] - s.particles.x[i]));
      mx = std::max(mx, std::abs((r - b.r0[k]) / b.r0[k]));
    }
  return mx;
}

Thermo measure_thermo(const System& s, const ForceTally& t) {
  Thermo th;
  th.step = s.step;
  th.time = s.time;
  th.volume = s.box.volume();
  const Sym6 kin = kinetic_tensor(s);
  for (int k = 0; k < 6; ++k) th.stress.v[k] = (kin.v[k] + t.virial.v[k]) / th.volume;
  th.pressure = th.stress.trace() / 3.0;
  th.e_kinetic = 0.5 * kin.trace();
  th.e_bond = t.e_bond;
  th.e_contact = t.e_contact;
  th.e_wall = t.e_wall;
  th.contacts = t.contacts();
  const std::size_t nb = s.bonds.count();
  th.frac_plastic = nb ? double(s.bonds.count_activated()) / double(nb) : 0.0;
  th.max_strain = max_bond_strain(s);
  return th;
}

}  // namespace gp
