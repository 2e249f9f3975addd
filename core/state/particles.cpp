#include "core/state/particles.hpp"

namespace gp {

template <class T>
static void apply(std::vector<T>& a, const std::vector<std::size_t>& order) {
  std::vector<T> out(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) out[k] = a[order[k]];
  a.swap(out);
}

void Particles::permute(const std::vector<std::size_t>& order) {
  apply(id, order);
  apply(type, order);
  apply(grain, order);
  apply(x, order);
  apply(v, order);
  apply(f, order);
  apply(image, order);
}

}  // namespace gp
