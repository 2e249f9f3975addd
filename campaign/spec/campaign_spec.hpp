#pragma once
// A campaign as the planner and runner see it: the YAML file validated
// against schemas/campaign.schema.json and converted, every default filled in
// (the defaults are read from the schema, the one definition of the format).
// Nothing downstream of this header touches YAML.
//
// Units: d = 1, m = 1, k = 1, tau = sqrt(m/k).
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/effects/effect_table.hpp"
#include "core/integrate/deformation.hpp"
#include "core/state/model.hpp"

namespace gp::campaign {

// The amorphous bonded solid grains (or the bulk block) are made of.
struct SolidSpec {
  double phi_insert = 0.65;  // packing fraction of the random insertion
  double bond_cutoff = 1.5;  // bonds between pairs closer than this when built, d
};

struct GrainsSpec {
  std::int64_t count = 0;  // number of grains
  double radius = 0.0;     // grain radius R, d
  bool smooth = true;      // spherical-wall smoothing of each grain's surface
  SolidSpec solid;
  double jamming_pressure = 1e-6;    // DEM jamming threshold, P R / k_DEM (dimensionless)
  double jamming_expansion = 1.002;  // linear expansion of the jammed box to break contacts
};

struct BulkSpec {
  double side = 0.0;  // cube edge, d
  SolidSpec solid;
};

struct FromDataSpec {
  std::string path;                // absolute path of the LAMMPS data file
  std::string written_path;        // as written in the campaign (relative to it)
  std::uint64_t content_hash = 0;  // FNV-1a 64 of the file's bytes: enters job ids instead of the name
};

enum class SceneKind { grains, bulk, from_data };

struct SceneSpec {
  SceneKind kind = SceneKind::grains;
  GrainsSpec grains;       // when kind == grains
  BulkSpec bulk;           // when kind == bulk
  FromDataSpec from_data;  // when kind == from_data
};

// One segment of the strain-rate schedule. Exactly one of until_strain,
// until_phi, for_strain is set, except in the last segment, where none need be
// (it then runs until the stop condition). A segment starts where the one
// before it ended (the first at strain 0). until_strain is the accumulated
// strain it ends at (a segment that starts beyond it is skipped), for_strain
// the strain it lasts from its start: known when the file is read unless an
// until_phi segment comes before it, then known when compaction crosses that
// phi (campaign/run/jobs.cpp resolves it). An adaptive segment has no fixed
// rate (rate is NaN) but the bounds and target of `adaptive`; its ends are
// judged at the rows.
struct RateStep {
  double rate = 0.0;                     // true per-edge strain rate, 1/tau, rate_scale already applied (NaN: adaptive)
  std::optional<AdaptiveRate> adaptive;  // rate_scale already applied to its target and bounds
  double until_strain = std::numeric_limits<double>::infinity();  // accumulated per-edge true strain
  double until_phi = std::numeric_limits<double>::quiet_NaN();    // packing fraction (NaN: not used)
  double for_strain = std::numeric_limits<double>::quiet_NaN();   // per-edge true strain from its start (NaN: not used)
  bool has_until_strain() const { return until_strain != std::numeric_limits<double>::infinity(); }
  bool has_until_phi() const { return until_phi == until_phi; }
  bool has_for_strain() const { return for_strain == for_strain; }
  // The per-edge strain at which a segment starting at `start` ends:
  // max(until_strain, start) or start + for_strain; infinity for an
  // until_phi or open segment (its end is not a strain).
  double end_strain(double start) const {
    if (has_until_strain()) return until_strain > start ? until_strain : start;
    if (has_for_strain()) return start + for_strain;
    return std::numeric_limits<double>::infinity();
  }
};

// Compaction stops at the first condition met; an unset one is NaN.
struct StopSpec {
  double phi = std::numeric_limits<double>::quiet_NaN();                // packing fraction
  double pressure = std::numeric_limits<double>::quiet_NaN();           // P / E_eff (E_eff from K = 1.24 k/d, nu = 1/4)
  double volumetric_strain = std::numeric_limits<double>::quiet_NaN();  // true volumetric strain = 3 x per-edge
  bool has_phi() const { return phi == phi; }
  bool has_pressure() const { return pressure == pressure; }
  bool has_volumetric_strain() const { return volumetric_strain == volumetric_strain; }
};

struct ProtocolSpec {
  double dt = 0.1;    // tau
  double skin = 0.3;  // d
  std::vector<RateStep> schedule;
  StopSpec stop;
  std::int64_t thermo_every = 1000;  // steps between time-series rows
};

enum class Sampler { random, sobol };
enum class Spacing { linear, log };

struct MeasureSpec {
  std::vector<double> targets;  // phi, strictly increasing (empty: measure nothing)
  std::int64_t phi_points = 10000000;
  Sampler phi_sampler = Sampler::random;
  bool moduli = false;  // measure K_P, G_P, nu_P
  double bulk_strain = 6e-4, shear_strain = 4e-4;
  bool strains = false;  // bond-strain histogram
  std::int64_t strain_bins = 200;
  Spacing strain_spacing = Spacing::linear;
  double strain_lo = -0.2, strain_hi = 0.2;  // histogram range (of |e| for log spacing)
  bool snapshot = false;
};

struct CheckpointSpec {
  double every_seconds = 900;                                     // wall seconds
  double every_strain = std::numeric_limits<double>::infinity();  // per-edge true strain (inf: none)
  int keep = 3;
};

// Everything a job's results depend on besides seed and eps_p: the base
// parameters of the file, with sweep.parameters overrides applied.
struct Variant {
  // (parameter path, canonical value) for each override; empty for the base.
  std::vector<std::pair<std::string, std::string>> overrides;
  SceneSpec scene;
  Effects effects;
  Model model;  // eps_p is set per job
  ProtocolSpec protocol;
  MeasureSpec measure;
};

struct CampaignSpec {
  std::string name, description;
  std::string file;                  // the campaign file, as given
  std::string dir;                   // its directory (relative paths resolve here)
  std::vector<double> eps_p;         // the sweep, in the file's order (range expanded)
  std::vector<std::uint64_t> seeds;  // default {1}
  std::vector<Variant> variants;     // at least one; [0] is the base when combine = one_at_a_time
  bool share_trajectories = true;
  CheckpointSpec checkpoint;
};

// The parameters of one compaction job: a variant, a seed and an eps_p.
struct CompactionJob {
  SceneSpec scene;
  std::uint64_t seed = 1;
  Effects effects;
  Model model;  // with eps_p
  ProtocolSpec protocol;
};

CompactionJob compaction_job(const CampaignSpec& c, std::size_t variant, std::uint64_t seed, double eps_p);

// Canonical strings of job parameters, for job ids: keys in a fixed order,
// numbers as %.17g, so the same parameters give the same string however the
// file spelled them. The build-scene job of (scene, seed):
std::string canonical(const SceneSpec& scene, std::uint64_t seed);
// A compaction job (includes its scene's string):
std::string canonical(const CompactionJob& job);
// Its model part, "model{k=...;...}", from the rows of model_params that are
// in the job string (core/state/model_params.hpp):
std::string canonical_model(const Model& model);
// The measurement at one target phi (the planner combines it with the
// compaction job's id):
std::string canonical(const MeasureSpec& measure, double phi_target);

}  // namespace gp::campaign
