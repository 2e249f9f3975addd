#pragma once
// The effects a scene can name, and the one table that maps their names to
// the switches the force kernels are compiled for. Add a row here when you
// add an effect (see docs/architecture.md, "How to add an effect").
#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace gp {

struct Effects {
  bool bonds = false;          // effects/bond_harmonic.hpp
  bool plasticity = false;     // effects/bond_plastic.hpp (needs bonds)
  bool contacts = false;       // effects/contact_harmonic.hpp
  bool contact_cubic = false;  // effects/contact_cubic.hpp (needs contacts)
  bool damping = false;        // effects/pair_damping.hpp (bonds and contacts)
  bool wall = false;           // effects/wall_spherical.hpp
  bool drag = false;           // effects/viscous_drag.hpp

  // The paper's model: everything but walls and drag.
  static Effects paper() { return {true, true, true, true, true, false, false}; }
  friend bool operator==(const Effects&, const Effects&) = default;
};

struct EffectRow {
  std::string_view name;
  bool Effects::*flag;
  std::string_view what;
};

inline constexpr std::array<EffectRow, 7> effect_table{{
    {"bonds", &Effects::bonds, "harmonic bonds k (r - r_eq)"},
    {"plasticity", &Effects::plasticity, "bond yield at eps_p: r_eq follows the strain beyond the cap"},
    {"contacts", &Effects::contacts, "harmonic repulsion k (d - r) between non-bonded particles closer than d"},
    {"contact_cubic", &Effects::contact_cubic, "anharmonic contact term k_cubic (d - r)^3"},
    {"damping", &Effects::damping, "pair damping Gamma rdot on bonds and contacts"},
    {"wall", &Effects::wall, "repulsive spherical wall (grain smoothing)"},
    {"drag", &Effects::drag, "viscous drag -drag v (quench of scene builders)"},
}};

// Parses effect names (throws std::invalid_argument naming an unknown one and
// listing the known ones) and checks the dependencies between them.
Effects effects_from_names(const std::vector<std::string>& names);
std::vector<std::string> effect_names(const Effects& e);
void check_effects(const Effects& e);  // throws std::invalid_argument

}  // namespace gp
