#include "core/effects/effect_table.hpp"

#include <stdexcept>

namespace gp {

Effects effects_from_names(const std::vector<std::string>& names) {
  Effects e;
  for (const std::string& n : names) {
    bool found = false;
    for (const EffectRow& row : effect_table)
      if (row.name == n) {
        e.*row.flag = true;
        found = true;
      }
    if (!found) {
      std::string known;
      for (const EffectRow& row : effect_table) known += (known.empty() ? "" : ", ") + std::string(row.name);
      throw std::invalid_argument("unknown effect '" + n + "' (known: " + known + ")");
    }
  }
  check_effects(e);
  return e;
}

std::vector<std::string> effect_names(const Effects& e) {
  std::vector<std::string> out;
  for (const EffectRow& row : effect_table)
    if (e.*row.flag) out.emplace_back(row.name);
  return out;
}

void check_effects(const Effects& e) {
  if (e.plasticity && !e.bonds) throw std::invalid_argument("effect 'plasticity' needs 'bonds'");
  if (e.contact_cubic && !e.contacts) throw std::invalid_argument("effect 'contact_cubic' needs 'contacts'");
}

}  // namespace gp
