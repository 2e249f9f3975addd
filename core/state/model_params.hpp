#pragma once
// The one table of the model's parameters (gp::Model): name, member, unit,
// default, bounds, where it appears, description. It drives the
// checkpoint's /grainpress/model attributes (campaign/checkpoint/
// checkpoint.cpp), the model part of the canonical job string that makes
// job ids (campaign/spec/canonical.cpp), the campaign reader's `model:`
// section (campaign/spec/load_campaign.cpp), and a test holds the campaign
// schema's `model` properties to it (tests/test_model_params.cpp). A new
// parameter is a member of Model and one row here (docs/architecture.md,
// "How to add an effect").
#include <array>
#include <cstddef>
#include <limits>
#include <string_view>

#include "core/state/model.hpp"

namespace gp {

enum class ParamKind {
  number,  // a double (Model::*number)
  flag,    // a bool (Model::*flag)
  cap,     // the PlasticCap (Model::*cap), written as one of cap_names
  point,   // a Vec3 (Model::*point)
};

// Whether a parameter is part of the canonical job string (and so of job
// ids). `always` is for the parameters of the first job format; a new one
// that changes trajectories takes `unless_default`: written only when it is
// not its default, so that the ids of every existing campaign stay the same
// (as the schedule's for_strain, campaign/spec/canonical.cpp).
enum class InJobId { always, unless_default, never };

inline constexpr std::array<std::string_view, 2> cap_names{"r0", "r_eq"};  // PlasticCap::r0, PlasticCap::r_eq

struct ModelParam {
  std::string_view name;  // checkpoint attribute, campaign key, job-string key: never renamed
  ParamKind kind;
  double Model::*number = nullptr;
  bool Model::*flag = nullptr;
  PlasticCap Model::*cap = nullptr;
  Vec3 Model::*point = nullptr;
  std::string_view unit;  // reduced units: d, m, k, tau = sqrt(m/k)
  // The default: the number, 0/1 for a flag, the index in cap_names for the
  // cap, every component for a point. Model's initialisers must agree (a
  // static_assert below).
  double value;
  // Bounds a campaign is held to (the schema's minimum/exclusiveMinimum and
  // maximum); infinite where nothing checks them.
  double lower = -std::numeric_limits<double>::infinity();
  bool lower_open = false;  // exclusive lower bound
  double upper = std::numeric_limits<double>::infinity();
  bool in_campaign = false;  // a property of the campaign's `model:` section
  InJobId in_job_id = InJobId::never;
  std::string_view description;  // the schema's, for those in_campaign
};

namespace model_param_rows {
constexpr ModelParam number(std::string_view name, double Model::*m, std::string_view unit, double value, double lower,
                            bool lower_open, double upper, bool in_campaign, InJobId id, std::string_view what) {
  return {name,  ParamKind::number, m,     nullptr,     nullptr, nullptr, unit, value,
          lower, lower_open,        upper, in_campaign, id,      what};
}
constexpr ModelParam loose(std::string_view name, double Model::*m, std::string_view unit, double value,
                           std::string_view what) {
  return {name,
          ParamKind::number,
          m,
          nullptr,
          nullptr,
          nullptr,
          unit,
          value,
          -std::numeric_limits<double>::infinity(),
          false,
          std::numeric_limits<double>::infinity(),
          false,
          InJobId::never,
          what};
}
inline constexpr double inf = std::numeric_limits<double>::infinity();
}  // namespace model_param_rows

// The order is that of the canonical job string (it must not change: job
// ids) and of the schema's properties.
inline constexpr auto model_params = [] {
  using namespace model_param_rows;
  return std::array<ModelParam, 13>{{
      number("k", &Model::k, "k", 1.0, 0, true, 1000, true, InJobId::always,
             "Bond stiffness k, in units of k (1 defines the unit)."),
      number("k_contact", &Model::k_contact, "k", 1.0, 0, false, 1000, true, InJobId::always,
             "Harmonic contact stiffness between non-bonded particles closer than d, in k (the paper: k)."),
      number("k_cubic", &Model::k_cubic, "k/d^2", 50.0, 0, false, 100000, true, InJobId::always,
             "Coefficient of the anharmonic contact term k_cubic (d - r)^3, in k/d^2 (the paper: 50)."),
      number("gamma", &Model::gamma, "sqrt(k m)", 1.0, 0, false, 1000, true, InJobId::always,
             "Pair damping strength Gamma on bonds and contacts, in sqrt(k m) (the paper: sqrt(k m))."),
      {"damping_weight", ParamKind::flag, nullptr, &Model::damping_weight, nullptr, nullptr, "", 1.0, 0, false, 1, true,
       InJobId::always,
       "Multiply the contact damping by w = 1 - (r/d)^8 (LAMMPS pair bpm/spring 'anharmonic yes', which made the "
       "paper's data)."},
      number("d", &Model::d, "d", 1.0, 0, true, 100, true, InJobId::always,
             "Particle diameter = contact range, in d (1 defines the unit)."),
      number("mass", &Model::mass, "m", 1.0, 0, true, 1000000, true, InJobId::always,
             "Particle mass, in m (1 defines the unit)."),
      // Not in a campaign's model section: sweep.eps_p sets it per job, in
      // these bounds (the schema's items of sweep.eps_p).
      number("eps_p", &Model::eps_p, "", 1.0, 0, true, 10, false, InJobId::always,
             "Plastic yield strain eps_p (1.0: never reached, the elastic limit)."),
      {"cap", ParamKind::cap, nullptr, nullptr, &Model::cap, nullptr, "", 0.0, 0, false, 1, true, InJobId::always,
       "Which strain the plastic cap bounds: 'r0' keeps |e - e_p| <= eps_p with e = (r - r0)/r0 (LAMMPS "
       "bpm/spring/plastic, which made the paper's data); 'r_eq' keeps |(r - r_eq)/r_eq| <= eps_p (the paper's "
       "wording)."},
      // The scene builders' quench and grain smoothing: in checkpoints, not
      // in campaigns.
      loose("drag", &Model::drag, "sqrt(k m)/d", 0.0, "Viscous drag -drag v on every particle."),
      {"wall_centre", ParamKind::point, nullptr, nullptr, nullptr, &Model::wall_centre, "d", 0.0, -inf, false, inf,
       false, InJobId::never, "Centre of the spherical wall (grain smoothing)."},
      loose("wall_radius", &Model::wall_radius, "d", 0.0,
            "Radius of the spherical wall: particles are pushed to stay within wall_radius - d/2."),
      loose("k_wall", &Model::k_wall, "k", 1.0, "Stiffness of the spherical wall."),
  }};
}();

// Model's initialisers are the table's defaults.
constexpr bool model_params_defaults_agree() {
  const Model m{};
  for (const ModelParam& p : model_params) {
    switch (p.kind) {
      case ParamKind::number:
        if (m.*p.number != p.value) return false;
        break;
      case ParamKind::flag:
        if ((m.*p.flag ? 1.0 : 0.0) != p.value) return false;
        break;
      case ParamKind::cap:
        if (double(m.*p.cap == PlasticCap::r0 ? 0 : 1) != p.value) return false;
        break;
      case ParamKind::point: {
        const Vec3 v = m.*p.point;
        if (v.x != p.value || v.y != p.value || v.z != p.value) return false;
        break;
      }
    }
  }
  return true;
}
static_assert(model_params_defaults_agree(), "model_params: a default differs from Model's initialiser");

// Every member of Model has its row: the rows' sizes cover sizeof(Model)
// but for padding, so a member of 8 bytes or more without a row fails this
// (a bool or an enum could hide in the padding after damping_weight or cap).
constexpr bool model_params_cover_model() {
  std::size_t bytes = 0;
  for (const ModelParam& p : model_params)
    bytes += p.kind == ParamKind::number ? sizeof(double)
             : p.kind == ParamKind::flag ? sizeof(bool)
             : p.kind == ParamKind::cap  ? sizeof(PlasticCap)
                                         : sizeof(Vec3);
  return bytes <= sizeof(Model) && sizeof(Model) - bytes < 16;  // the rest is padding after the bool and the cap
}
static_assert(model_params_cover_model(), "model_params: a member of Model has no row");

inline const ModelParam* find_model_param(std::string_view name) {
  for (const ModelParam& p : model_params)
    if (p.name == name) return &p;
  return nullptr;
}

}  // namespace gp
