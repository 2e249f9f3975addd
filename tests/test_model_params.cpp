// The model parameter table (core/state/model_params.hpp) and what it
// drives: the campaign schema's model properties agree with it, the job
// strings and ids it writes are those written before it existed, and the
// checkpoint and the campaign reader carry every row.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "campaign/checkpoint/checkpoint.hpp"
#include "campaign/plan/plan.hpp"
#include "campaign/spec/load_campaign.hpp"
#include "campaign/spec/schema_check.hpp"
#include "campaign_fixture.hpp"
#include "core/state/model_params.hpp"
#include "core/system/system.hpp"

using namespace gp;
using namespace gp::campaign;
using namespace gp::checkpoint;
namespace fs = std::filesystem;

namespace {

double number_of(const YAML::Node& n) { return std::strtod(n.Scalar().c_str(), nullptr); }

// The row's value as it sits in a Model, in the table's encoding of `value`.
double encoded(const Model& m, const ModelParam& p) {
  switch (p.kind) {
    case ParamKind::number: return m.*p.number;
    case ParamKind::flag: return m.*p.flag ? 1.0 : 0.0;
    case ParamKind::cap: return m.*p.cap == PlasticCap::r0 ? 0.0 : 1.0;
    case ParamKind::point: return (m.*p.point).x;
  }
  return 0.0;
}

// A Model with every parameter away from its default and from each other.
Model every_parameter_moved() {
  Model m;
  double x = 0.125;
  for (const ModelParam& p : model_params) {
    switch (p.kind) {
      case ParamKind::number: m.*p.number = p.value + (x += 0.25); break;
      case ParamKind::flag: m.*p.flag = p.value == 0.0; break;
      case ParamKind::cap: m.*p.cap = p.value == 0.0 ? PlasticCap::r_eq : PlasticCap::r0; break;
      case ParamKind::point: m.*p.point = {x + 1, x + 2, x + 3}; break;
    }
  }
  return m;
}

}  // namespace

TEST_CASE(
    "The schema's model properties are the parameter table's rows: names - types - defaults - bounds - "
    "descriptions",
    "[spec]") {
  const YAML::Node props = CampaignSchema::get().root()["properties"]["model"]["properties"];
  REQUIRE(props.IsMap());
  std::vector<std::string> schema_names, table_names;
  for (const auto& kv : props) schema_names.push_back(kv.first.Scalar());
  for (const ModelParam& p : model_params)
    if (p.in_campaign) table_names.emplace_back(p.name);
  CHECK(schema_names == table_names);  // the same order, too
  for (const ModelParam& p : model_params) {
    if (!p.in_campaign) continue;
    const YAML::Node s = props[std::string(p.name)];
    INFO(p.name);
    REQUIRE(s.IsMap());
    CHECK(s["description"].Scalar() == p.description);
    switch (p.kind) {
      case ParamKind::number:
        CHECK(s["type"].Scalar() == "number");
        CHECK(number_of(s["default"]) == p.value);
        CHECK(bool(s["exclusiveMinimum"]) == p.lower_open);
        CHECK(bool(s["minimum"]) == !p.lower_open);
        CHECK(number_of(s[p.lower_open ? "exclusiveMinimum" : "minimum"]) == p.lower);
        CHECK(number_of(s["maximum"]) == p.upper);
        break;
      case ParamKind::flag:
        CHECK(s["type"].Scalar() == "boolean");
        CHECK(s["default"].Scalar() == (p.value != 0.0 ? "true" : "false"));
        break;
      case ParamKind::cap: {
        CHECK(s["type"].Scalar() == "string");
        std::vector<std::string> names;
        for (const auto& n : s["enum"]) names.push_back(n.Scalar());
        CHECK(names == std::vector<std::string>(cap_names.begin(), cap_names.end()));
        CHECK(s["default"].Scalar() == cap_names[std::size_t(p.value)]);
        break;
      }
      case ParamKind::point: FAIL("a point in the campaign's model section"); break;
    }
  }
  // eps_p is swept, not written in the model section: its bounds are those
  // of sweep.eps_p's values
  const ModelParam* eps_p = find_model_param("eps_p");
  REQUIRE(eps_p);
  CHECK(!eps_p->in_campaign);
  const YAML::Node items =
      CampaignSchema::get().root()["properties"]["sweep"]["properties"]["eps_p"]["anyOf"][0]["items"];
  CHECK(eps_p->lower_open);
  CHECK(number_of(items["exclusiveMinimum"]) == eps_p->lower);
  CHECK(number_of(items["maximum"]) == eps_p->upper);
}

TEST_CASE("Every member of Model has exactly one row of the parameter table", "[spec]") {
  // Moving each row's member moves a distinct part of the model: no two rows
  // name the same member (the size check in model_params.hpp covers the rest).
  std::set<std::string> names;
  for (const ModelParam& p : model_params) CHECK(names.insert(std::string(p.name)).second);
  for (std::size_t a = 0; a < model_params.size(); ++a) {
    Model m;
    const ModelParam& p = model_params[a];
    switch (p.kind) {
      case ParamKind::number: m.*p.number += 1.0; break;
      case ParamKind::flag: m.*p.flag = !(m.*p.flag); break;
      case ParamKind::cap: m.*p.cap = PlasticCap::r_eq; break;
      case ParamKind::point: (m.*p.point).x += 1.0; break;
    }
    const Model d;
    for (std::size_t b = 0; b < model_params.size(); ++b) {
      INFO(model_params[a].name << " moved, " << model_params[b].name << " read");
      CHECK((encoded(m, model_params[b]) != encoded(d, model_params[b])) == (a == b));
    }
  }
}

// The ids below are those `grainpress plan` printed for campaigns/*.yaml at
// bcc3bda, before the parameter table (the compaction jobs; every other id
// of a campaign derives from them or from the scene). A changed id means a
// changed canonical string: old results would no longer be found.
TEST_CASE("The compaction ids of the shipped campaigns are those computed before the parameter table", "[spec]") {
  const std::map<std::string, std::set<std::string>> expected{
      {"accuracy.yaml",
       {"c58721293153e3da", "51e6d10202a0e310", "e7e043a69d25c936", "19a1858b25e0dc34", "f5204420abfa92bb",
        "9a608f6e513a5098", "de6a060d315c0c3e", "aab0bb88f1e4505d", "b08e78129cad69a4", "8f5e86a15b39117e",
        "49b20afc27a3f9ac", "5b9a5657b26ea1d9", "61e6ccddcbd64163"}},
      {"bulk.yaml",
       {"5826114928a4151f", "cd4afc7ff2109529", "1a745953fe421a33", "39a37058d2776dfa", "bbe8d778e816a9ce",
        "04c5be8bc687ff52", "49f38ff90465270b"}},
      {"paper-small-bulk.yaml",
       {"fd7efeaa3e16c972", "7e581910f4bf5ac3", "aa0a5f66c881c907", "87c49b58eb847ecb", "b42e6822a04702ee"}},
      {"paper-small.yaml",
       {"0a8fe3c844391f63", "20241a557ea1fafe", "f9ce68e2e66428c4", "e93a2b6ae855d958", "0425f007aad07e31"}},
      {"paper.yaml",
       {"50c264d8fcb56639", "d4273ea0f300470f", "789425e562432bad", "86efd42daf28b232", "44699384a119f15e",
        "9668f7a0407150e2", "51d00e862b648bdd"}},
      {"quickstart.yaml", {"c1c137f4c06714e7", "376323d9c31fa82c", "580257dfd7dc4b26"}},
  };
  const fs::path campaigns = fs::path(GP_SOURCE_DIR) / "campaigns";
  std::set<std::string> files;
  for (const auto& e : fs::directory_iterator(campaigns))
    if (e.path().extension() == ".yaml") files.insert(e.path().filename().string());
  for (const auto& [f, ids] : expected) CHECK(files.count(f) == 1);
  for (const auto& [f, ids] : expected) {
    INFO(f);
    std::set<std::string> got;
    for (const PlannedJob& j : make_plan(load_campaign((campaigns / f).string())).jobs)
      if (j.kind == store::JobKind::compact) got.insert(j.id);
    // A campaign may gain variants since (accuracy.yaml's adaptive ones):
    // every id computed before the table must still be planned.
    std::vector<std::string> missing;
    std::set_difference(ids.begin(), ids.end(), got.begin(), got.end(), std::back_inserter(missing));
    CHECK(missing.empty());
  }
}

// The literal is what canonical() wrote at bcc3bda, before the parameter
// table, for a job whose every model parameter is away from its default
// (drag and the wall are not in the job string: they change no campaign
// trajectory).
TEST_CASE("The model part of the job string is the one written before the parameter table", "[spec]") {
  Model m;
  m.k = 2;
  m.k_contact = 0.5;
  m.k_cubic = 10;
  m.gamma = 0.25;
  m.damping_weight = false;
  m.d = 1.5;
  m.mass = 3;
  m.eps_p = 0.07;
  m.cap = PlasticCap::r_eq;
  m.drag = 0.3;
  m.wall_radius = 5;
  m.k_wall = 2;
  m.wall_centre = {1, 2, 3};
  CHECK(canonical_model(m) ==
        "model{k=2;k_contact=0.5;k_cubic=10;gamma=0.25;damping_weight=false;d=1.5;mass=3;eps_p=0.070000000000000007;"
        "cap=r_eq}");
  Model paper;
  paper.eps_p = 0.05;
  CHECK(canonical_model(paper) ==
        "model{k=1;k_contact=1;k_cubic=50;gamma=1;damping_weight=true;d=1;mass=1;eps_p=0.050000000000000003;cap=r0}");
}

TEST_CASE("A checkpoint carries every row of the parameter table away from its default", "[checkpoint]") {
  System s;
  s.box = Box::cube(4.0);
  s.particles.add(1, {1.0, 1.0, 1.0});
  s.particles.add(2, {2.0, 1.0, 1.0});
  s.bonds = Bonds::from_pairs(2, {BondPair{0, 1, 1.0}});
  s.effects.bonds = true;
  s.model = every_parameter_moved();
  const fs::path file = gp_test::scratch_dir("model_params_checkpoint") / "a.h5";
  write_checkpoint(file, s, CheckpointExtra{});
  const Model read = read_checkpoint(file).system.model;
  for (const ModelParam& p : model_params) {
    INFO(p.name);
    CHECK(encoded(read, p) == encoded(s.model, p));
    CHECK(encoded(read, p) != p.value);
    if (p.kind == ParamKind::point) CHECK(read.*p.point == s.model.*p.point);
  }
}

TEST_CASE("The campaign reader reads every row of the model section and defaults each to the table's value", "[spec]") {
  const Model moved = every_parameter_moved();
  std::string model = "model:\n";
  for (const ModelParam& p : model_params) {
    if (!p.in_campaign) continue;
    model += "  " + std::string(p.name) + ": ";
    switch (p.kind) {
      case ParamKind::number: model += std::to_string(moved.*p.number); break;
      case ParamKind::flag: model += moved.*p.flag ? "true" : "false"; break;
      case ParamKind::cap: model += moved.*p.cap == PlasticCap::r0 ? "r0" : "r_eq"; break;
      case ParamKind::point: break;
    }
    model += "\n";
  }
  const fs::path dir = gp_test::scratch_dir("model_params_reader");
  const CampaignSpec written = load_campaign(
      gp_test::write_campaign(dir, gp_test::tiny_campaign_text("[0.05]") + model, "written.yaml").string());
  const CampaignSpec defaulted =
      load_campaign(gp_test::write_campaign(dir, gp_test::tiny_campaign_text("[0.05]"), "defaulted.yaml").string());
  for (const ModelParam& p : model_params) {
    if (!p.in_campaign) continue;
    INFO(p.name);
    const double want =
        p.kind == ParamKind::number ? std::strtod(std::to_string(moved.*p.number).c_str(), nullptr) : encoded(moved, p);
    CHECK(encoded(written.variants.at(0).model, p) == want);
    CHECK(encoded(defaulted.variants.at(0).model, p) == p.value);
  }
}
