// Canonical text of job parameters, hashed by the planner into job ids. The
// key order is fixed here (never the file's), numbers are %.17g (so 0.1 and
// 1e-1 give the same text, and every double reads back exactly), and the
// string starts with a format tag: change the tag when the meaning of a field
// changes, so old ids are not reused for different physics.
//
// What is NOT in here, on purpose: checkpoint policy, share_trajectories, the
// campaign's name and description, the measurement targets in the
// compaction's string (none of them changes a trajectory).
#include <cmath>
#include <cstdio>
#include <string>

#include "campaign/spec/campaign_spec.hpp"
#include "core/state/model_params.hpp"

namespace gp::campaign {

namespace {

class Canon {
 public:
  explicit Canon(const char* tag) {
    s_ = tag;
    s_ += "{";
  }
  Canon& num(const char* key, double x) {
    char buf[40];
    if (std::isnan(x)) std::snprintf(buf, sizeof buf, "none");
    else if (std::isinf(x)) std::snprintf(buf, sizeof buf, x > 0 ? "inf" : "-inf");
    else std::snprintf(buf, sizeof buf, "%.17g", x == 0.0 ? 0.0 : x);  // -0 and 0 alike
    return raw(key, buf);
  }
  Canon& integer(const char* key, std::int64_t x) { return raw(key, std::to_string(x)); }
  Canon& uinteger(const char* key, std::uint64_t x) { return raw(key, std::to_string(x)); }
  Canon& boolean(const char* key, bool b) { return raw(key, b ? "true" : "false"); }
  Canon& word(const char* key, const char* w) { return raw(key, w); }
  Canon& raw(const char* key, const std::string& v) {
    if (!first_) s_ += ";";
    first_ = false;
    s_ += key;
    s_ += "=";
    s_ += v;
    return *this;
  }
  std::string str() const { return s_ + "}"; }

 private:
  std::string s_;
  bool first_ = true;
};

std::string solid(const SolidSpec& s) {
  return Canon("solid").num("phi_insert", s.phi_insert).num("bond_cutoff", s.bond_cutoff).str();
}

std::string hex64(std::uint64_t h) {
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace

// The rows of model_params that are in the job string, in the table's order
// (that of the first job format: k, k_contact, k_cubic, gamma,
// damping_weight, d, mass, eps_p, cap); a row `unless_default` only when it
// differs from its default.
std::string canonical_model(const Model& m) {
  Canon c("model");
  for (const ModelParam& p : model_params) {
    if (p.in_job_id == InJobId::never) continue;
    const bool is_default = [&] {
      switch (p.kind) {
        case ParamKind::number: return m.*p.number == p.value;
        case ParamKind::flag: return (m.*p.flag ? 1.0 : 0.0) == p.value;
        case ParamKind::cap: return double(m.*p.cap == PlasticCap::r0 ? 0 : 1) == p.value;
        case ParamKind::point: return m.*p.point == Vec3{p.value, p.value, p.value};
      }
      return false;
    }();
    if (p.in_job_id == InJobId::unless_default && is_default) continue;
    const std::string key(p.name);
    switch (p.kind) {
      case ParamKind::number: c.num(key.c_str(), m.*p.number); break;
      case ParamKind::flag: c.boolean(key.c_str(), m.*p.flag); break;
      case ParamKind::cap: c.word(key.c_str(), m.*p.cap == PlasticCap::r_eq ? "r_eq" : "r0"); break;
      case ParamKind::point: {
        const Vec3 v = m.*p.point;
        c.raw(key.c_str(), Canon("vec").num("x", v.x).num("y", v.y).num("z", v.z).str());
        break;
      }
    }
  }
  return c.str();
}

std::string canonical(const SceneSpec& scene, std::uint64_t seed) {
  switch (scene.kind) {
    case SceneKind::grains: {
      const GrainsSpec& g = scene.grains;
      return Canon("gp-scene-v1")
          .word("kind", "grains")
          .integer("count", g.count)
          .num("radius", g.radius)
          .boolean("smooth", g.smooth)
          .raw("solid", solid(g.solid))
          .num("jamming_pressure", g.jamming_pressure)
          .num("jamming_expansion", g.jamming_expansion)
          .uinteger("seed", seed)
          .str();
    }
    case SceneKind::bulk:
      return Canon("gp-scene-v1")
          .word("kind", "bulk")
          .num("side", scene.bulk.side)
          .raw("solid", solid(scene.bulk.solid))
          .uinteger("seed", seed)
          .str();
    case SceneKind::from_data:
      // The file's content, not its name; a data file has no seed.
      return Canon("gp-scene-v1")
          .word("kind", "from_data")
          .raw("content_fnv1a64", hex64(scene.from_data.content_hash))
          .str();
  }
  return {};
}

std::string canonical(const CompactionJob& job) {
  std::string effects;
  for (const std::string& n : effect_names(job.effects)) effects += (effects.empty() ? "" : ",") + n;
  const std::string model = canonical_model(job.model);
  std::string schedule = "[";
  for (std::size_t i = 0; i < job.protocol.schedule.size(); ++i) {
    const RateStep& r = job.protocol.schedule[i];
    Canon seg("seg");
    seg.num("rate", r.rate).num("until_strain", r.until_strain).num("until_phi", r.until_phi);
    // Only when used: the strings (and ids) of schedules without it are those from before it existed.
    if (r.has_for_strain()) seg.num("for_strain", r.for_strain);
    // Likewise: an adaptive segment (its rate is "none").
    if (r.adaptive)
      seg.num("inertial_number", r.adaptive->inertial_number)
          .num("rate_min", r.adaptive->rate_min)
          .num("rate_max", r.adaptive->rate_max)
          .num("max_factor", r.adaptive->max_factor);
    if (i) schedule += ",";
    schedule += seg.str();
  }
  schedule += "]";
  const StopSpec& st = job.protocol.stop;
  const std::string stop = Canon("stop")
                               .num("phi", st.phi)
                               .num("pressure", st.pressure)
                               .num("volumetric_strain", st.volumetric_strain)
                               .str();
  const std::string protocol = Canon("protocol")
                                   .num("dt", job.protocol.dt)
                                   .num("skin", job.protocol.skin)
                                   .raw("schedule", schedule)
                                   .raw("stop", stop)
                                   .integer("thermo_every", job.protocol.thermo_every)
                                   .str();
  return Canon("gp-compaction-v1")
      .raw("scene", canonical(job.scene, job.scene.kind == SceneKind::from_data ? 0 : job.seed))
      .uinteger("seed", job.seed)
      .raw("effects", "[" + effects + "]")
      .raw("model", model)
      .raw("protocol", protocol)
      .str();
}

std::string canonical(const MeasureSpec& m, double phi_target) {
  Canon c("gp-measure-v1");
  c.num("phi_target", phi_target)
      .integer("phi_points", m.phi_points)
      .word("phi_sampler", m.phi_sampler == Sampler::sobol ? "sobol" : "random");
  c.boolean("moduli", m.moduli);
  if (m.moduli) c.num("bulk_strain", m.bulk_strain).num("shear_strain", m.shear_strain);
  c.boolean("strains", m.strains);
  if (m.strains)
    c.integer("strain_bins", m.strain_bins)
        .word("strain_spacing", m.strain_spacing == Spacing::log ? "log" : "linear")
        .num("strain_lo", m.strain_lo)
        .num("strain_hi", m.strain_hi);
  c.boolean("snapshot", m.snapshot);
  return c.str();
}

CompactionJob compaction_job(const CampaignSpec& c, std::size_t variant, std::uint64_t seed, double eps_p) {
  const Variant& v = c.variants.at(variant);
  CompactionJob j{v.scene, seed, v.effects, v.model, v.protocol};
  j.model.eps_p = eps_p;
  return j;
}

}  // namespace gp::campaign
