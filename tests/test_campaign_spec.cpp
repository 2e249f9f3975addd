// The campaign file format: every example validates, every bad file fails
// with an error naming the line, column and field it is about (written in its
// first line: "# expect: LINE:COL FIELD"), nothing crashes, defaults are the
// paper's (core/state/model.hpp), and job ids do not depend on how a file
// spells its numbers or orders its keys.
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "campaign/spec/load_campaign.hpp"
#include "campaign/spec/schema_check.hpp"
#include "core/effects/effect_table.hpp"
#include "core/state/model.hpp"

namespace fs = std::filesystem;
using namespace gp::campaign;

namespace {

const fs::path source_dir = fs::path(GP_TEST_DIR).parent_path();

std::vector<fs::path> yaml_files(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".yaml") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::string first_line(const fs::path& p) {
  std::ifstream in(p);
  std::string l;
  std::getline(in, l);
  return l;
}

fs::path scratch(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / ("gp_spec_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

struct Run {
  int status;
  std::string out;
};

Run run_binary(const std::string& args) {
  const std::string cmd = std::string(GP_BINARY) + " " + args + " 2>&1";
  FILE* f = ::popen(cmd.c_str(), "r");
  REQUIRE(f != nullptr);
  std::string out;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, f)) out.append(buf, n);
  const int st = ::pclose(f);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

const char* minimal = R"(name: t
scene:
  grains:
    count: 8
    radius: 3
sweep:
  eps_p: [1.0, 0.1]
protocol:
  schedule:
    - {rate: 1.0e-4}
  stop:
    phi: 0.9
)";

}  // namespace

TEST_CASE("Every example campaign in campaigns/ validates", "[spec]") {
  const auto files = yaml_files(source_dir / "campaigns");
  REQUIRE(files.size() >= 5);  // quickstart, paper, paper-small, bulk, accuracy
  for (const fs::path& f : files) {
    INFO(f.string());
    const auto errors = validate_campaign(f.string());
    for (const auto& e : errors) UNSCOPED_INFO(e.str());
    CHECK(errors.empty());
  }
}

TEST_CASE("Every bad campaign fails with an error at the line - column and field its first line names", "[spec]") {
  const auto files = yaml_files(source_dir / "tests" / "bad_campaigns");
  REQUIRE(files.size() >= 20);
  for (const fs::path& f : files) {
    const std::string head = first_line(f);
    INFO(f.filename().string() << ": " << head);
    REQUIRE(head.rfind("# expect: ", 0) == 0);
    std::istringstream ss(head.substr(10));
    std::string where, path;
    ss >> where;
    const auto errors = validate_campaign(f.string());
    REQUIRE(!errors.empty());
    for (const auto& e : errors) {
      UNSCOPED_INFO(e.str());
      CHECK(e.file == f.string());
      CHECK(!e.message.empty());
      CHECK(e.line >= 1);
      CHECK(e.column >= 1);
    }
    bool matched = false;
    if (where == "syntax") {
      // A syntax error is found where the parser gives up: at the broken
      // construct or within the next few lines of it.
      int line = 0;
      ss >> line;
      std::getline(ss >> std::ws, path);
      for (const auto& e : errors)
        matched |=
            e.path == path && e.message.rfind("YAML syntax error: ", 0) == 0 && e.line >= line && e.line <= line + 3;
    } else {
      std::getline(ss >> std::ws, path);
      int line = 0, col = 0;
      REQUIRE(std::sscanf(where.c_str(), "%d:%d", &line, &col) == 2);
      for (const auto& e : errors) matched |= e.line == line && e.column == col && e.path == path;
    }
    CHECK(matched);
  }
}

TEST_CASE("Type and range errors say what was expected and what was found", "[spec]") {
  const auto e = validate_campaign((source_dir / "tests/bad_campaigns/eps_p_not_a_number.yaml").string());
  REQUIRE(e.size() == 1);
  CHECK(e[0].str() == (source_dir / "tests/bad_campaigns/eps_p_not_a_number.yaml").string() +
                          ":9:16: sweep.eps_p[1]: expected a number in (0, 10], got 'abc'");
  const auto u = validate_campaign((source_dir / "tests/bad_campaigns/unknown_scene_key.yaml").string());
  REQUIRE(u.size() == 1);
  CHECK(u[0].message == "unknown key 'radiu' (allowed: count, radius, smooth, solid, jamming)");
}

TEST_CASE("grainpress validate prints ok or the errors and exits 0 or 2", "[spec]") {
  const Run good = run_binary("validate " + (source_dir / "campaigns/quickstart.yaml").string() + " " +
                              (source_dir / "campaigns/paper.yaml").string());
  CHECK(good.status == 0);
  CHECK(good.out == "ok\n");
  for (const char* bad : {"eps_p_too_large.yaml", "syntax_unclosed_list.yaml", "top_level_list.yaml",
                          "plasticity_without_bonds.yaml", "empty_document.yaml"}) {
    const fs::path f = source_dir / "tests/bad_campaigns" / bad;
    const Run r = run_binary("validate " + f.string());
    INFO(bad << ": " << r.out);
    CHECK(r.status == 2);
    CHECK(r.out.rfind(f.string() + ":", 0) == 0);
    CHECK(r.out.find("ok\n") == std::string::npos);
  }
  const Run missing = run_binary("validate /nonexistent/campaign.yaml");
  CHECK(missing.status == 2);
  CHECK(missing.out.find("/nonexistent/campaign.yaml:1:1: (top level): cannot open the file") == 0);
}

TEST_CASE("Junk input of every kind is an error - never a crash", "[spec]") {
  std::vector<std::pair<std::string, std::string>> junk = {
      {"empty.yaml", ""},
      {"spaces.yaml", "   \n\n  \n"},
      {"scalar.yaml", "just a sentence\n"},
      {"number.yaml", "42\n"},
      {"list.yaml", "- 1\n- 2\n"},
      {"nested_lists.yaml", std::string(5000, '[') + std::string(5000, ']') + "\n"},
      {"deep_maps.yaml",
       [] {
         std::string s = "name: x\ndescription:\n";
         for (int i = 0; i < 100; ++i) s += std::string(2 * (i + 1), ' ') + "k:\n";
         return s;
       }()},
      {"huge_numbers.yaml", std::string(minimal) + "model:\n  k: 1e308\n  gamma: 99999999999999999999999999\n"},
      {"long_name.yaml", "name: " + std::string(100000, 'a') + "\n"},
      {"bad_key_types.yaml", "? [a, b]\n: 1\nname: x\n"},
      {"tabs.yaml", "name:\tx\n\tscene: 1\n"},
      {"null_everywhere.yaml", "name:\nscene:\nsweep:\nprotocol:\n"},
      {"wrong_containers.yaml", "name: x\nscene: []\nsweep: {eps_p: {}}\nprotocol: []\neffects: {}\nmodel: []\n"},
      {"anchors.yaml", std::string(minimal) + "measure: &m\n  targets: [0.7]\ncheckpoint: *m\n"},
  };
  std::mt19937 rng(12345);
  for (int k = 0; k < 20; ++k) {
    std::string bytes(200 + 50 * k, '\0');
    for (char& c : bytes) c = static_cast<char>(rng() & 0xff);
    junk.emplace_back("binary" + std::to_string(k) + ".yaml", bytes);
  }
  // Byte-level damage to a valid campaign.
  for (int k = 0; k < 40; ++k) {
    std::string t = minimal;
    t[rng() % t.size()] = "\0:[]{}-#&*!|>'\"%@`,?\t"[rng() % 22];
    t.erase(rng() % t.size(), rng() % 4);
    junk.emplace_back("damaged" + std::to_string(k) + ".yaml", t);
  }
  for (const auto& [name, text] : junk) {
    INFO(name);
    const fs::path p = scratch(name, text);
    std::vector<SpecError> errors;
    REQUIRE_NOTHROW(errors = validate_campaign(p.string()));
    for (const auto& e : errors) {
      UNSCOPED_INFO(e.str());
      CHECK(e.line >= 1);
      CHECK(e.column >= 1);
      CHECK(!e.message.empty());
      // valijson never met a node it could not read (the last-resort message).
      CHECK(e.message.find("cannot check this document") == std::string::npos);
    }
    if (name.rfind("damaged", 0) != 0) CHECK(!errors.empty());  // damage may leave a valid file
  }
  // And through the binary: exit 2, no signal.
  for (const char* name : {"nested_lists.yaml", "binary3.yaml", "wrong_containers.yaml", "long_name.yaml"}) {
    const fs::path p = fs::temp_directory_path() / ("gp_spec_test_" + std::to_string(::getpid())) / name;
    const Run r = run_binary("validate '" + p.string() + "'");
    INFO(name << ": " << r.out);
    CHECK(r.status == 2);
    CHECK(r.out.rfind(p.string() + ":", 0) == 0);
  }
}

TEST_CASE("The schema's defaults are the paper's model (core/state/model.hpp) and its effects", "[spec]") {
  const fs::path f = scratch("defaults.yaml", minimal);
  const CampaignSpec c = load_campaign(f.string());
  REQUIRE(c.variants.size() == 1);
  const gp::Model paper;  // the core's defaults, the paper's values
  const gp::Model& m = c.variants[0].model;
  CHECK(m.k == paper.k);
  CHECK(m.k_contact == paper.k_contact);
  CHECK(m.k_cubic == paper.k_cubic);
  CHECK(m.gamma == paper.gamma);
  CHECK(m.damping_weight == paper.damping_weight);
  CHECK(m.d == paper.d);
  CHECK(m.mass == paper.mass);
  CHECK(m.cap == paper.cap);
  CHECK(c.variants[0].effects == gp::Effects::paper());
  CHECK(c.variants[0].protocol.dt == 0.1);  // the paper's timestep
  CHECK(c.seeds == std::vector<std::uint64_t>{1});
  CHECK(c.share_trajectories);
  CHECK(c.eps_p == std::vector<double>{1.0, 0.1});
}

TEST_CASE("The schema's effect names are exactly the effect table's", "[spec]") {
  const CampaignSchema& s = CampaignSchema::get();
  std::vector<std::string> schema_names;
  for (const auto& n : s.root()["properties"]["effects"]["items"]["enum"]) schema_names.push_back(n.Scalar());
  std::vector<std::string> table;
  for (const auto& row : gp::effect_table) table.emplace_back(row.name);
  CHECK(schema_names == table);
}

TEST_CASE("Every field of the schema is documented", "[spec]") {
  const CampaignSchema& s = CampaignSchema::get();
  std::vector<std::string> undocumented;
  std::function<void(const YAML::Node&, const std::string&)> walk = [&](const YAML::Node& n, const std::string& at) {
    if (!n.IsMap()) return;
    if (n["properties"])
      for (const auto& kv : n["properties"]) {
        const std::string name = at + "." + kv.first.Scalar();
        if (!kv.second["description"] && !kv.second["$ref"]) undocumented.push_back(name);
        walk(kv.second, name);
      }
    if (n["items"]) walk(n["items"], at + "[]");
    if (n["anyOf"])
      for (const auto& b : n["anyOf"]) walk(b, at);
    if (n["definitions"])
      for (const auto& kv : n["definitions"]) walk(kv.second, "#" + kv.first.Scalar());
  };
  walk(s.root(), "");
  for (const auto& u : undocumented) UNSCOPED_INFO(u);
  CHECK(undocumented.empty());
}

TEST_CASE("An eps_p range has its ends exact and the spacing it names", "[spec]") {
  std::string t = minimal;
  t.replace(t.find("eps_p: [1.0, 0.1]"), 17, "eps_p: {from: 0.01, to: 1.0, count: 5}");
  const CampaignSpec c = load_campaign(scratch("range.yaml", t).string());
  REQUIRE(c.eps_p.size() == 5);
  CHECK(c.eps_p.front() == 0.01);
  CHECK(c.eps_p.back() == 1.0);
  // Geometric: each ratio 10^(1/2); pow's error is a few ulp.
  for (std::size_t i = 1; i < 5; ++i) CHECK(c.eps_p[i] / c.eps_p[i - 1] == Approx(std::sqrt(10.0)).epsilon(1e-14));
}

TEST_CASE("The canonical job string is the same however the file orders keys or spells numbers", "[spec]") {
  const char* a = R"(name: a
scene:
  grains:
    count: 8
    radius: 3
model:
  k_cubic: 50
  gamma: 1
sweep:
  eps_p: [0.1]
protocol:
  dt: 0.1
  schedule:
    - {rate: 1.0e-4, until_strain: 0.01}
    - {rate: 0.001}
  stop:
    phi: 0.9
measure:
  targets: [0.7]
  phi: {points: 100000}
)";
  const char* b = R"(protocol:
  stop: {phi: 9e-1}
  schedule:
    - {until_strain: 1e-2, rate: 0.0001}
    - rate: 1e-3
  dt: 1e-1
measure:
  phi: {points: 1e5}
  targets: [7e-1]
sweep: {eps_p: [1e-1]}
model: {gamma: 1.0, k_cubic: 5.0e+1}
scene: {grains: {radius: 3.0, count: 8}}
name: b
)";
  const CampaignSpec ca = load_campaign(scratch("a.yaml", a).string());
  const CampaignSpec cb = load_campaign(scratch("b.yaml", b).string());
  const std::string ja = canonical(compaction_job(ca, 0, 1, ca.eps_p[0]));
  const std::string jb = canonical(compaction_job(cb, 0, 1, cb.eps_p[0]));
  CHECK(ja == jb);
  CHECK(canonical(ca.variants[0].scene, 1) == canonical(cb.variants[0].scene, 1));
  CHECK(canonical(ca.variants[0].measure, ca.variants[0].measure.targets[0]) ==
        canonical(cb.variants[0].measure, cb.variants[0].measure.targets[0]));
  // %.17g: the string holds every bit of every number.
  CHECK(ja.find("eps_p=0.10000000000000001") != std::string::npos);
  // And it changes when a parameter does.
  CHECK(canonical(compaction_job(ca, 0, 2, 0.1)) != ja);
  CHECK(canonical(compaction_job(ca, 0, 1, 0.05)) != ja);
  CHECK(canonical(ca.variants[0].scene, 1) != canonical(ca.variants[0].scene, 2));
  // Checkpoint policy and names are not parameters of a job.
  std::string c = a;
  c += "checkpoint: {every_seconds: 5, keep: 9}\nshare_trajectories: false\n";
  c.replace(0, 7, "name: c");
  const CampaignSpec cc = load_campaign(scratch("c.yaml", c).string());
  CHECK(canonical(compaction_job(cc, 0, 1, 0.1)) == ja);
}

TEST_CASE("A for_strain segment is read - enters the canonical string - and leaves schedules without it alone",
          "[spec]") {
  std::string t = minimal;
  const std::string open = "    - {rate: 1.0e-4}\n";
  t.replace(t.find(open), open.size(),
            "    - {rate: 1.0e-4, until_strain: 0.03}\n    - {rate: 1.0e-5, until_phi: 0.545}\n"
            "    - {rate: 1.0e-9, for_strain: 1.0e-5}\n    - {rate: 1.0e-8, for_strain: 1.0e-4}\n"
            "    - {rate: 1.0e-6}\n");
  const CampaignSpec c = load_campaign(scratch("for_strain.yaml", t).string());
  const std::vector<RateStep>& s = c.variants[0].protocol.schedule;
  REQUIRE(s.size() == 5);
  CHECK(s[2].has_for_strain());
  CHECK(s[2].for_strain == 1e-5);
  CHECK(!s[2].has_until_strain());
  CHECK(!s[2].has_until_phi());
  CHECK(s[3].for_strain == 1e-4);
  CHECK(!s[0].has_for_strain());
  CHECK(!s[4].has_for_strain());
  // Where a segment ends, from where it starts: until_strain is absolute (a
  // segment starting beyond it lasts nothing), for_strain relative.
  CHECK(s[0].end_strain(0.0) == 0.03);
  CHECK(s[0].end_strain(0.05) == 0.05);
  CHECK(s[2].end_strain(0.1) == 0.1 + 1e-5);
  CHECK(std::isinf(s[1].end_strain(0.1)));
  CHECK(std::isinf(s[4].end_strain(0.1)));

  const std::string j = canonical(compaction_job(c, 0, 1, c.eps_p[0]));
  CHECK(j.find("for_strain=1.0000000000000001e-05") != std::string::npos);
  // The same schedule with an until_strain in its place is another job.
  std::string u = t;
  u.replace(u.find("for_strain: 1.0e-5"), 18, "until_strain: 0.2");
  const CampaignSpec cu = load_campaign(scratch("until_strain.yaml", u).string());
  CHECK(canonical(compaction_job(cu, 0, 1, cu.eps_p[0])) != j);
  // Segments without it keep the text they had before for_strain existed,
  // so the ids of existing jobs do not change (test_plan.cpp checks the
  // quick start's ids).
  const CampaignSpec m = load_campaign(scratch("minimal.yaml", minimal).string());
  CHECK(canonical(compaction_job(m, 0, 1, m.eps_p[0])).find("for_strain") == std::string::npos);
}

TEST_CASE("Swept parameters become variants - checked like the fields they replace", "[spec]") {
  std::string t = minimal;
  t.replace(
      t.find("sweep:\n  eps_p: [1.0, 0.1]\n"), 27,
      "sweep:\n  eps_p: [1.0, 0.1]\n  parameters:\n    protocol.dt: [0.05, 0.1, 0.2]\n    model.k_cubic: [0, 50]\n");
  const CampaignSpec product = load_campaign(scratch("product.yaml", t).string());
  // 0.1 and 50 are the base values: the product has 3 x 2 distinct variants.
  CHECK(product.variants.size() == 6);
  std::string one = t;
  one.insert(one.find("  parameters:"), "  combine: one_at_a_time\n");
  const CampaignSpec oat = load_campaign(scratch("oat.yaml", one).string());
  // base + dt 0.05 + dt 0.2 + k_cubic 0 (dt 0.1 and k_cubic 50 are the base itself).
  REQUIRE(oat.variants.size() == 4);
  CHECK(oat.variants[0].overrides.empty());
  CHECK(oat.variants[1].protocol.dt == 0.05);
  CHECK(oat.variants[1].model.k_cubic == 50.0);
  CHECK(oat.variants[3].model.k_cubic == 0.0);
  CHECK(oat.variants[3].protocol.dt == 0.1);
}
