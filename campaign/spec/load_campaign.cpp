// Reading a campaign: syntax -> structure (duplicate keys, depth) -> schema ->
// the checks a schema cannot express -> CampaignSpec. Each stage reports every
// error it finds, located; a later stage runs only on a document the earlier
// ones accepted, so conversion can trust types and ranges.
//
// Hostile sizes. A campaign is a few kB and a few hundred YAML nodes; what is
// read is bounded before any stage walks it: at most 1 MiB of file, and at
// most 20000 nodes with every alias counted as the nodes it names (a first
// pass over yaml-cpp's parse events, before the document is built). yaml-cpp
// shares an aliased node, so a 500-byte "billion laughs" (nine anchors, each
// nine aliases of the one before) loads in microseconds, but every walk over
// it (structure check, valijson, the spec reader) visits 9^9 nodes: it ran
// for ever. The pass counts each anchor's expanded size once and refuses the
// alias that takes the document past the budget, naming its line, column and
// anchor; an alias inside the node it names (a cycle) is refused too. With
// these bounds reading and checking the document takes well under a second
// at worst. What can take longer is a large sweep: each swept value and each
// combination of values is checked on its own copy of the document (about
// 0.4 ms each: 10000 combinations take 4 s, the limit of 100000 some 40 s),
// so those loops poll the runner's SIGINT/SIGTERM flag (campaign/run/
// signals.hpp; it stays 0 where no handler is installed, as in validate and
// plan, which a signal ends at once) and stop with "interrupted while
// loading".
// Measured (`grainpress validate`, this machine, process start included):
// 1 MiB in one scalar 0.4 s, in one comment 0.13 s, 20000 nodes in a list or
// a mapping under 0.2 s (100000 took 0.8 s, hence 20000: the examples in
// campaigns/ have 54 to 214 nodes), a 500-byte alias bomb 0.02 s.
// yaml-cpp scans about 4 MB/s of plain scalar, and the file was allowed 16
// MiB (4 s of scanning); a campaign is a few kB, so 1 MiB still leaves a
// hundredfold margin. Lists whose items must be distinct (eps_p, seeds) are
// checked with a set, not pairwise.
#include "campaign/spec/load_campaign.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <unordered_map>

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

#include "campaign/run/signals.hpp"
#include "campaign/spec/schema_check.hpp"
#include "campaign/spec/yaml_path.hpp"
#include "core/state/model_params.hpp"

namespace gp::campaign {

namespace {

namespace fs = std::filesystem;

constexpr std::size_t max_file_bytes = 1u << 20;  // a campaign is a few kB; see the top of the file
constexpr std::size_t max_scalar_chars = 4096;    // longer strings: junk (and std::regex recursion)
constexpr int max_depth = 64;                     // the format nests 5 deep
constexpr std::size_t max_variants = 100000;
constexpr std::size_t max_nodes = 20000;  // with aliases expanded; campaigns/ has 54 to 214

// ---------------------------------------------------------------- stage 0
// The node budget: counts the nodes of the document as every later walk
// will see them (an alias counts as the expanded size of what it names) and
// stops the parse at the first node past max_nodes.
struct BudgetExceeded {
  YAML::Mark mark;
  std::string message;
};

class NodeBudget : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& m, YAML::anchor_t a) override { leaf(m, a); }
  void OnScalar(const YAML::Mark& m, const std::string&, YAML::anchor_t a, const std::string&) override { leaf(m, a); }
  void OnAlias(const YAML::Mark& m, YAML::anchor_t a) override {
    auto it = anchors_.find(a);
    if (it == anchors_.end()) return;  // unknown anchor: the parser reports it
    const Anchor& an = it->second;
    if (an.open)
      throw BudgetExceeded{m, "alias *" + an.name + " is inside the node it names (anchor &" + an.name + " at line " +
                                  std::to_string(an.mark.line + 1) + "): a cycle"};
    total_ += an.size;
    if (total_ > max_nodes)
      throw BudgetExceeded{m, "alias *" + an.name + " (anchor &" + an.name + " at line " +
                                  std::to_string(an.mark.line + 1) + ", " + std::to_string(an.size) +
                                  " nodes) makes the document larger than " + std::to_string(max_nodes) +
                                  " nodes with its aliases expanded (a campaign has a few hundred): an alias bomb?"};
  }
  void OnSequenceStart(const YAML::Mark& m, const std::string&, YAML::anchor_t a, YAML::EmitterStyle::value) override {
    open(m, a);
  }
  void OnSequenceEnd() override { close(); }
  void OnMapStart(const YAML::Mark& m, const std::string&, YAML::anchor_t a, YAML::EmitterStyle::value) override {
    open(m, a);
  }
  void OnMapEnd() override { close(); }
  void OnAnchor(const YAML::Mark&, const std::string& name) override { pending_name_ = name; }

 private:
  struct Anchor {
    std::string name;
    YAML::Mark mark;
    std::size_t size = 0;  // nodes, aliases within expanded
    bool open = false;
  };
  void count(const YAML::Mark& m) {
    if (++total_ > max_nodes)
      throw BudgetExceeded{m, "more than " + std::to_string(max_nodes) + " nodes (a campaign has a few hundred)"};
  }
  void name(const YAML::Mark& m, YAML::anchor_t a, bool open) {
    if (a == YAML::NullAnchor) return;
    anchors_[a] = Anchor{pending_name_, m, 1, open};
    pending_name_.clear();
  }
  void leaf(const YAML::Mark& m, YAML::anchor_t a) {
    count(m);
    name(m, a, false);
  }
  void open(const YAML::Mark& m, YAML::anchor_t a) {
    count(m);
    name(m, a, true);
    stack_.push_back({a, total_ - 1});
  }
  void close() {
    if (stack_.empty()) return;
    const auto [a, start] = stack_.back();
    stack_.pop_back();
    if (a == YAML::NullAnchor) return;
    Anchor& an = anchors_[a];
    an.size = total_ - start;
    an.open = false;
  }

  std::size_t total_ = 0;
  std::string pending_name_;
  std::unordered_map<YAML::anchor_t, Anchor> anchors_;
  std::vector<std::pair<YAML::anchor_t, std::size_t>> stack_;  // open containers: anchor, total at start
};

// Throws BudgetExceeded, or the parser's own exceptions for bad syntax.
void check_node_budget(const std::string& text) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  NodeBudget budget;
  while (parser.HandleNextDocument(budget)) {
  }
}

Path P(std::initializer_list<const char*> keys) {
  Path p;
  for (const char* k : keys) p = child(p, std::string(k));
  return p;
}

// Numbers in messages: six digits are enough to recognise a value.
std::string fmt_num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

// ---------------------------------------------------------------- stage 2
// What the schema cannot see, because yaml-cpp keeps it and valijson's
// adapter hides it: repeated keys, keys that are not names, absurd depth,
// text that is not UTF-8 (YAML is Unicode; yaml-cpp passes any bytes, and
// valijson's character count reads past a table on a run of continuation
// bytes: found by tests/fuzz/fuzz_campaign.cpp).

// The offset of the first byte that is not part of a well-formed UTF-8
// sequence (no overlong forms, no surrogates, nothing above U+10FFFF), or npos.
std::size_t bad_utf8_at(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t len = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // the range of the second byte
    if (c >= 0xC2 && c <= 0xDF) len = 2;
    else if (c == 0xE0) len = 3, lo = 0xA0;
    else if (c >= 0xE1 && c <= 0xEC) len = 3;
    else if (c == 0xED) len = 3, hi = 0x9F;
    else if (c >= 0xEE && c <= 0xEF) len = 3;
    else if (c == 0xF0) len = 4, lo = 0x90;
    else if (c >= 0xF1 && c <= 0xF3) len = 4;
    else if (c == 0xF4) len = 4, hi = 0x8F;
    else return i;
    if (i + len > s.size()) return i;
    for (std::size_t k = 1; k < len; ++k) {
      const unsigned char b = static_cast<unsigned char>(s[i + k]);
      if (k == 1 ? (b < lo || b > hi) : (b < 0x80 || b > 0xBF)) return i;
    }
    i += len;
  }
  return std::string::npos;
}

std::string utf8_error(const std::string& s, std::size_t at) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02X", static_cast<unsigned char>(s[at]));
  return "expected UTF-8 text, got the byte " + std::string(buf) + " at byte " + std::to_string(at + 1) +
         " that starts no valid character";
}
void check_structure(const YAML::Node& n, const Path& p, int depth, const std::string& file,
                     std::vector<SpecError>& errors, Location fallback) {
  const Location here = location_of(n, fallback);
  if (depth > max_depth) {
    errors.push_back(
        {file, here.line, here.column, to_string(p), "nested more than " + std::to_string(max_depth) + " levels deep"});
    return;
  }
  if (n.IsScalar() && n.Scalar().size() > max_scalar_chars) {
    errors.push_back({file, here.line, here.column, to_string(p),
                      "expected a value of at most " + std::to_string(max_scalar_chars) + " characters, got " +
                          std::to_string(n.Scalar().size())});
  } else if (n.IsScalar()) {
    if (const std::size_t bad = bad_utf8_at(n.Scalar()); bad != std::string::npos)
      errors.push_back({file, here.line, here.column, to_string(p), utf8_error(n.Scalar(), bad)});
  } else if (n.IsSequence()) {
    long i = 0;
    for (const auto& x : n) check_structure(x, child(p, i++), depth + 1, file, errors, here);
  } else if (n.IsMap()) {
    std::map<std::string, Location> seen;
    for (auto it = n.begin(); it != n.end(); ++it) {
      const Location kl = location_of(it->first, here);
      if (!it->first.IsScalar()) {
        errors.push_back(
            {file, kl.line, kl.column, to_string(p), "expected a key name, got " + describe_value(it->first)});
        continue;
      }
      const std::string key = it->first.Scalar();
      if (key.size() > max_scalar_chars) {
        errors.push_back({file, kl.line, kl.column, to_string(p),
                          "key longer than " + std::to_string(max_scalar_chars) + " characters"});
        continue;
      }
      if (const std::size_t bad = bad_utf8_at(key); bad != std::string::npos) {
        errors.push_back({file, kl.line, kl.column, to_string(p), "in a key: " + utf8_error(key, bad)});
        continue;
      }
      auto [pos, fresh] = seen.emplace(key, kl);
      if (!fresh) {
        errors.push_back(
            {file, kl.line, kl.column, to_string(child(p, key)),
             "duplicate key '" + key + "' (first given at line " + std::to_string(pos->second.line) + ")"});
        continue;
      }
      check_structure(it->second, child(p, key), depth + 1, file, errors, kl);
    }
  }
}

// ---------------------------------------------------------------- stage 4
// Reads a schema-valid document into spec structs, defaults from the schema,
// and checks what the schema cannot express.
class Reader {
 public:
  Reader(const YAML::Node& root, const CampaignSchema& schema, std::string file, std::string dir)
      : root_(root), schema_(schema), file_(std::move(file)), dir_(std::move(dir)) {}

  std::vector<SpecError> errors;

  void error(const Path& p, const std::string& msg) {
    const Lookup l = lookup(root_, p);
    errors.push_back({file_, l.where.line, l.where.column, to_string(p), msg});
  }

  bool has(const Path& p) const {
    const Lookup l = lookup(root_, p);
    return l.found && !l.node.IsNull();
  }
  YAML::Node node(const Path& p) const {
    const Lookup l = lookup(root_, p);
    return l.found ? l.node : YAML::Node(YAML::NodeType::Undefined);
  }
  // The value written in the file, else the schema's default.
  YAML::Node value(const Path& p, bool* from_file = nullptr) const {
    const Lookup l = lookup(root_, p);
    if (from_file) *from_file = l.found;
    if (l.found) return l.node;
    return schema_.default_at(p);
  }

  // NaN if neither written nor defaulted.
  double number(const Path& p) {
    bool written = false;
    const YAML::Node n = value(p, &written);
    if (!n.IsDefined() || !n.IsScalar()) return std::nan("");
    const std::string& s = n.Scalar();
    if (written && n.Tag() == "!") {
      error(p, "expected a number, got the quoted string " + describe_value(n) + " (write it without quotes)");
      return std::nan("");
    }
    char* end = nullptr;
    const double x = std::strtod(s.c_str(), &end);
    if (end == s.c_str() || *end != '\0' || !std::isfinite(x)) {
      error(p, "expected a finite number, got " + describe_value(n));
      return std::nan("");
    }
    return x;
  }
  std::int64_t integer(const Path& p, std::int64_t fallback) {
    const double x = number(p);
    if (std::isnan(x)) return fallback;
    if (x != std::floor(x) || std::fabs(x) > 9007199254740992.0) {
      error(p, "expected an integer, got " + describe_value(node(p)));
      return fallback;
    }
    return static_cast<std::int64_t>(x);
  }
  bool boolean(const Path& p, bool fallback) {
    bool written = false;
    const YAML::Node n = value(p, &written);
    if (!n.IsDefined() || !n.IsScalar()) return fallback;
    if (written && n.Tag() == "!") {
      error(p, "expected true or false, got the quoted string " + describe_value(n));
      return fallback;
    }
    return n.Scalar() == "true";
  }
  std::string string(const Path& p, const std::string& fallback = "") {
    const YAML::Node n = value(p);
    if (!n.IsDefined() || !n.IsScalar()) return fallback;
    return n.Scalar();
  }
  std::size_t size(const Path& p) const {
    const YAML::Node n = node(p);
    return n.IsSequence() || n.IsMap() ? n.size() : 0;
  }

  Variant variant();
  void sweep(CampaignSpec& c, const Variant& base);
  void top(CampaignSpec& c);

 private:
  SceneSpec scene();
  SolidSpec solid(const Path& p);
  Effects effects();
  Model model();
  ProtocolSpec protocol();
  AdaptiveRate adaptive_rate(const Path& a, double scale);
  MeasureSpec measure(const ProtocolSpec& protocol);

  YAML::Node root_;
  const CampaignSchema& schema_;
  std::string file_, dir_;
};

SolidSpec Reader::solid(const Path& p) {
  SolidSpec s;
  s.phi_insert = number(child(p, "phi_insert"));
  s.bond_cutoff = number(child(p, "bond_cutoff"));
  return s;
}

std::uint64_t fnv1a_file(const std::string& path, bool& ok) {
  std::ifstream in(path, std::ios::binary);
  ok = static_cast<bool>(in);
  std::uint64_t h = 1469598103934665603ull;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    for (std::streamsize i = 0; i < in.gcount(); ++i) {
      h ^= static_cast<unsigned char>(buf[i]);
      h *= 1099511628211ull;
    }
  }
  return h;
}

SceneSpec Reader::scene() {
  SceneSpec s;
  if (has(P({"scene", "grains"}))) {
    s.kind = SceneKind::grains;
    const Path g = P({"scene", "grains"});
    s.grains.count = integer(child(g, "count"), 0);
    s.grains.radius = number(child(g, "radius"));
    s.grains.smooth = boolean(child(g, "smooth"), true);
    s.grains.solid = solid(child(g, "solid"));
    s.grains.jamming_pressure = number(P({"scene", "grains", "jamming", "pressure"}));
    s.grains.jamming_expansion = number(P({"scene", "grains", "jamming", "expansion"}));
  } else if (has(P({"scene", "bulk"}))) {
    s.kind = SceneKind::bulk;
    s.bulk.side = number(P({"scene", "bulk", "side"}));
    s.bulk.solid = solid(P({"scene", "bulk", "solid"}));
  } else {
    s.kind = SceneKind::from_data;
    const Path p = P({"scene", "from_data", "path"});
    s.from_data.written_path = string(p);
    fs::path f(s.from_data.written_path);
    if (f.is_relative()) f = fs::path(dir_) / f;
    std::error_code ec;
    f = fs::absolute(f, ec).lexically_normal();
    s.from_data.path = f.string();
    if (!fs::is_regular_file(f, ec)) {
      error(p, "no such file '" + s.from_data.written_path + "' (looked for " + s.from_data.path +
                   "; relative paths start at the campaign file's directory)");
    } else {
      bool ok = false;
      s.from_data.content_hash = fnv1a_file(s.from_data.path, ok);
      if (!ok) error(p, "cannot read '" + s.from_data.path + "'");
    }
  }
  return s;
}

Effects Reader::effects() {
  const Path p = P({"effects"});
  const YAML::Node list = value(p);
  std::vector<std::string> names;
  for (const auto& x : list) names.push_back(x.Scalar());
  std::map<std::string, std::size_t> first_effect;
  for (std::size_t i = 0; i < names.size(); ++i)
    if (auto [it, fresh] = first_effect.emplace(names[i], i); !fresh && has(p))
      error(child(p, static_cast<long>(i)),
            "expected distinct effects, got '" + names[i] + "' again (as in [" + std::to_string(it->second) + "])");
  Effects e;
  for (const std::string& n : names) {
    // The schema's enum lists the table's names (a test checks they agree);
    // this catches them drifting apart all the same.
    bool found = false;
    for (const EffectRow& row : effect_table)
      if (row.name == n) {
        e.*row.flag = true;
        found = true;
      }
    if (!found) {
      error(p, "unknown effect '" + n + "'");
      return e;
    }
  }
  // Dependencies between effects (core/effects/effect_table.cpp, check_effects).
  auto index_of = [&](const std::string& n) {
    return static_cast<long>(std::find(names.begin(), names.end(), n) - names.begin());
  };
  const bool written = has(p);
  auto where = [&](const std::string& n) { return written ? child(p, index_of(n)) : p; };
  if (e.plasticity && !e.bonds) error(where("plasticity"), "effect 'plasticity' needs 'bonds' (add it to effects)");
  if (e.contact_cubic && !e.contacts)
    error(where("contact_cubic"), "effect 'contact_cubic' needs 'contacts' (add it to effects)");
  try {
    check_effects(e);
  } catch (const std::invalid_argument& bad) {
    if (errors.empty()) error(p, bad.what());  // a dependency added to the table but not here
  }
  return e;
}

// The rows of model_params in a campaign's model section (defaults from the
// schema, which a test holds to the table; eps_p comes from the sweep).
Model Reader::model() {
  Model m;
  for (const ModelParam& row : model_params) {
    if (!row.in_campaign) continue;
    const Path p = child(P({"model"}), std::string(row.name));
    switch (row.kind) {
      case ParamKind::number: m.*row.number = number(p); break;
      case ParamKind::flag: m.*row.flag = boolean(p, row.value != 0.0); break;
      case ParamKind::cap: m.*row.cap = string(p, "r0") == "r_eq" ? PlasticCap::r_eq : PlasticCap::r0; break;
      case ParamKind::point: break;  // none (the static_assert below)
    }
  }
  return m;
}
static_assert(std::none_of(model_params.begin(), model_params.end(),
                           [](const ModelParam& p) { return p.in_campaign && p.kind == ParamKind::point; }),
              "the campaign reader reads no point from the model section yet");

AdaptiveRate Reader::adaptive_rate(const Path& a, double scale) {
  AdaptiveRate r;
  r.inertial_number = number(child(a, "inertial_number")) * scale;
  r.rate_min = number(child(a, "rate_min")) * scale;
  r.rate_max = number(child(a, "rate_max")) * scale;
  r.max_factor = number(child(a, "max_factor"));
  if (!(r.inertial_number > 0))
    error(child(a, "inertial_number"), "expected a positive inertial number, got " + fmt_num(r.inertial_number));
  if (!(r.rate_min > 0)) error(child(a, "rate_min"), "expected a positive rate, got " + fmt_num(r.rate_min));
  if (!(r.rate_max >= r.rate_min))
    error(child(a, "rate_max"), "expected rate_max at least rate_min = " + fmt_num(r.rate_min) + ", got " +
                                    fmt_num(r.rate_max) + " (the bounds are reversed)");
  if (r.rate_max > 0.1)
    error(child(a, "rate_max"), "rate_max x protocol.rate_scale = " + fmt_num(r.rate_max) +
                                    " per tau: expected at most 0.1 (that is no longer a compaction, it is an impact)");
  if (!(r.max_factor > 1)) error(child(a, "max_factor"), "expected a factor above 1, got " + fmt_num(r.max_factor));
  return r;
}

ProtocolSpec Reader::protocol() {
  ProtocolSpec pr;
  pr.dt = number(P({"protocol", "dt"}));
  pr.skin = number(P({"protocol", "skin"}));
  const double scale = number(P({"protocol", "rate_scale"}));
  pr.thermo_every = integer(P({"protocol", "thermo_every"}), 1000);

  const Path stop = P({"protocol", "stop"});
  if (has(child(stop, "phi"))) pr.stop.phi = number(child(stop, "phi"));
  if (has(child(stop, "pressure"))) pr.stop.pressure = number(child(stop, "pressure"));
  if (has(child(stop, "volumetric_strain"))) pr.stop.volumetric_strain = number(child(stop, "volumetric_strain"));

  const Path sched = P({"protocol", "schedule"});
  const std::size_t n = size(sched);
  // Where the segments so far end: exactly, or at least (after an until_phi
  // segment, whose strain is known only when compaction gets there).
  double last_strain = 0.0, last_phi = 0.0;
  bool last_exact = true;
  std::string last_end = "the previous segment's until_strain";  // what last_strain is, for messages
  for (std::size_t i = 0; i < n; ++i) {
    const Path seg = child(sched, static_cast<long>(i));
    RateStep r;
    const bool fixed = has(child(seg, "rate")), adaptive = has(child(seg, "adaptive"));
    if (fixed == adaptive)
      error(fixed ? child(seg, "adaptive") : seg, fixed
                                                      ? "give either rate or adaptive, not both"
                                                      : "expected a rate or an adaptive rate (give rate or adaptive)");
    if (fixed) {
      r.rate = number(child(seg, "rate")) * scale;
      if (r.rate > 0.1)
        error(child(seg, "rate"),
              "rate x protocol.rate_scale = " + fmt_num(r.rate) +
                  " per tau: expected at most 0.1 (that is no longer a compaction, it is an impact)");
    } else if (adaptive) {
      r.rate = std::nan("");
      r.adaptive = adaptive_rate(child(seg, "adaptive"), scale);
    }
    const bool us = has(child(seg, "until_strain")), up = has(child(seg, "until_phi")),
               fo = has(child(seg, "for_strain"));
    if (int(us) + int(up) + int(fo) > 1) {
      error(child(seg, fo ? "for_strain" : "until_phi"),
            std::string("give one of until_strain, until_phi, for_strain, not ") +
                (us && up && fo ? "all three"
                 : us && up     ? "both until_strain and until_phi"
                 : us           ? "both until_strain and for_strain"
                                : "both until_phi and for_strain"));
    } else if (!us && !up && !fo && i + 1 < n) {
      error(seg, "only the last segment may run until the stop condition: give until_strain, until_phi or for_strain");
    }
    if (us) {
      r.until_strain = number(child(seg, "until_strain"));
      if (!(r.until_strain > last_strain))
        error(child(seg, "until_strain"), "expected a strain above " + last_end + " = " + fmt_num(last_strain) +
                                              ", got " + fmt_num(r.until_strain) +
                                              " (until_strain is the accumulated strain, it must increase)");
      if (pr.stop.has_volumetric_strain() && !(3.0 * r.until_strain < pr.stop.volumetric_strain))
        error(child(seg, "until_strain"), "expected a per-edge strain below protocol.stop.volumetric_strain / 3 = " +
                                              fmt_num(pr.stop.volumetric_strain / 3.0) + ", got " +
                                              fmt_num(r.until_strain) + " (compaction stops before this segment ends)");
      last_strain = std::max(last_strain, r.until_strain);
      last_end = "the previous segment's until_strain";
    }
    if (fo) {
      r.for_strain = number(child(seg, "for_strain"));
      last_strain = r.end_strain(last_strain);
      last_end = last_exact ? "the previous segment's end" : "the least strain at which the previous segment ends";
      if (pr.stop.has_volumetric_strain() && !(3.0 * last_strain < pr.stop.volumetric_strain))
        error(child(seg, "for_strain"), "expected the segment to end below protocol.stop.volumetric_strain / 3 = " +
                                            fmt_num(pr.stop.volumetric_strain / 3.0) +
                                            ", but it ends at a per-edge strain of " + (last_exact ? "" : "at least ") +
                                            fmt_num(last_strain) + " (compaction stops before this segment ends)");
    }
    if (up) {
      r.until_phi = number(child(seg, "until_phi"));
      if (!(r.until_phi > last_phi))
        error(child(seg, "until_phi"), "expected a phi above the previous segment's until_phi = " + fmt_num(last_phi) +
                                           ", got " + fmt_num(r.until_phi));
      if (pr.stop.has_phi() && !(r.until_phi < pr.stop.phi))
        error(child(seg, "until_phi"), "expected a phi below protocol.stop.phi = " + fmt_num(pr.stop.phi) + ", got " +
                                           fmt_num(r.until_phi) + " (compaction stops before this segment ends)");
      last_phi = std::max(last_phi, r.until_phi);
      last_exact = false;
      last_end = "the least strain at which the previous segment ends";
    }
    if (r.adaptive && (us || fo)) {
      // its end is judged at the rows: at or past the strain written
      last_exact = false;
      last_end = "the least strain at which the previous segment ends";
    }
    pr.schedule.push_back(r);
  }
  return pr;
}

MeasureSpec Reader::measure(const ProtocolSpec& pr) {
  MeasureSpec m;
  if (!has(P({"measure"}))) return m;
  const Path t = P({"measure", "targets"});
  const std::size_t n = size(t);
  for (std::size_t i = 0; i < n; ++i) {
    const Path ti = child(t, static_cast<long>(i));
    const double phi = number(ti);
    if (!m.targets.empty() && !(phi > m.targets.back()))
      error(ti, "expected a phi above the previous target " + fmt_num(m.targets.back()) + ", got " + fmt_num(phi) +
                    " (targets are met in the order compaction reaches them: write them increasing)");
    if (pr.stop.has_phi() && !(phi < pr.stop.phi))
      error(ti, "expected a phi below protocol.stop.phi = " + fmt_num(pr.stop.phi) + ", got " + fmt_num(phi) +
                    " (compaction stops before reaching it)");
    m.targets.push_back(phi);
  }
  m.phi_points = integer(P({"measure", "phi", "points"}), m.phi_points);
  m.phi_sampler = string(P({"measure", "phi", "sampler"}), "random") == "sobol" ? Sampler::sobol : Sampler::random;
  m.moduli = has(P({"measure", "moduli"}));
  m.bulk_strain = number(P({"measure", "moduli", "bulk_strain"}));
  m.shear_strain = number(P({"measure", "moduli", "shear_strain"}));
  m.strains = has(P({"measure", "strains"}));
  m.strain_bins = integer(P({"measure", "strains", "bins"}), m.strain_bins);
  m.strain_spacing = string(P({"measure", "strains", "spacing"}), "linear") == "log" ? Spacing::log : Spacing::linear;
  const Path range = P({"measure", "strains", "range"});
  if (has(range)) {
    m.strain_lo = number(child(range, 0L));
    m.strain_hi = number(child(range, 1L));
    if (!(m.strain_lo < m.strain_hi))
      error(child(range, 1L),
            "expected an upper edge above the lower edge " + fmt_num(m.strain_lo) + ", got " + fmt_num(m.strain_hi));
    else if (m.strain_spacing == Spacing::log && !(m.strain_lo > 0))
      error(child(range, 0L),
            "expected a positive lower edge with log spacing (bins of |e|), got " + fmt_num(m.strain_lo));
  } else if (m.strain_spacing == Spacing::log) {
    m.strain_lo = 1e-6;
    m.strain_hi = 1.0;
  }
  m.snapshot = boolean(P({"measure", "snapshot"}), false);
  return m;
}

Variant Reader::variant() {
  Variant v;
  v.scene = scene();
  v.effects = effects();
  v.model = model();
  v.protocol = protocol();
  v.measure = measure(v.protocol);
  return v;
}

void Reader::top(CampaignSpec& c) {
  c.name = string(P({"name"}));
  c.description = string(P({"description"}));
  c.share_trajectories = boolean(P({"share_trajectories"}), true);
  c.checkpoint.every_seconds = number(P({"checkpoint", "every_seconds"}));
  if (has(P({"checkpoint", "every_strain"}))) c.checkpoint.every_strain = number(P({"checkpoint", "every_strain"}));
  c.checkpoint.keep = static_cast<int>(integer(P({"checkpoint", "keep"}), 3));
}

void Reader::sweep(CampaignSpec& c, const Variant& base) {
  const Path e = P({"sweep", "eps_p"});
  const YAML::Node en = node(e);
  if (en.IsSequence()) {
    std::map<double, std::size_t> first_eps_p;  // value -> its index
    for (std::size_t i = 0; i < en.size(); ++i) {
      const Path ei = child(e, static_cast<long>(i));
      const double x = number(ei);
      if (!std::isnan(x))
        if (auto [it, fresh] = first_eps_p.emplace(x, c.eps_p.size()); !fresh)
          error(ei,
                "expected distinct values, got " + fmt_num(x) + " again (as in [" + std::to_string(it->second) + "])");
      c.eps_p.push_back(x);
    }
  } else {
    const double from = number(child(e, "from")), to = number(child(e, "to"));
    const std::int64_t count = integer(child(e, "count"), 1);
    const bool log = string(child(e, "spacing"), "log") == "log";
    if (count == 1 && from != to) {
      error(child(e, "to"), "with count 1, expected to = from = " + fmt_num(from) + ", got " + fmt_num(to));
    } else if (count > 1 && !(from < to)) {
      error(child(e, "to"), "expected a value above from = " + fmt_num(from) + ", got " + fmt_num(to));
    }
    for (std::int64_t i = 0; i < count; ++i) {
      const double f = count > 1 ? static_cast<double>(i) / static_cast<double>(count - 1) : 0.0;
      double x = log ? from * std::pow(to / from, f) : from + (to - from) * f;
      if (i == count - 1) x = to;  // the end is exact, not a product of rounded factors
      if (i == 0) x = from;
      c.eps_p.push_back(x);
    }
  }
  if (c.eps_p.size() > 1 && !base.effects.plasticity)
    error(e, "several eps_p but effect 'plasticity' is not in effects: every job would be the same");

  const bool seeds = has(P({"sweep", "seeds"})), replicas = has(P({"sweep", "replicas"}));
  if (seeds && replicas) error(P({"sweep", "replicas"}), "give seeds or replicas, not both");
  if (seeds) {
    const std::size_t n = size(P({"sweep", "seeds"}));
    std::map<std::uint64_t, std::size_t> first_seed;  // seed -> its index
    for (std::size_t i = 0; i < n; ++i) {
      const Path si = child(P({"sweep", "seeds"}), static_cast<long>(i));
      const auto seed = static_cast<std::uint64_t>(integer(si, 0));
      if (auto [it, fresh] = first_seed.emplace(seed, c.seeds.size()); !fresh)
        error(si, "expected distinct seeds, got " + std::to_string(seed) + " again (as in [" +
                      std::to_string(it->second) + "])");
      c.seeds.push_back(seed);
    }
  } else if (replicas) {
    const std::int64_t n = integer(P({"sweep", "replicas"}), 1);
    for (std::int64_t i = 1; i <= n; ++i) c.seeds.push_back(static_cast<std::uint64_t>(i));
  } else {
    c.seeds.push_back(1);
  }
}

// A YAML value as canonical text, for the labels of parameter variants.
std::string canonical_yaml(const YAML::Node& n) {
  if (n.IsSequence()) {
    std::string s = "[";
    for (std::size_t i = 0; i < n.size(); ++i) s += (i ? "," : "") + canonical_yaml(n[i]);
    return s + "]";
  }
  if (n.IsMap()) {
    std::map<std::string, std::string> kv;
    for (auto it = n.begin(); it != n.end(); ++it) kv[it->first.Scalar()] = canonical_yaml(it->second);
    std::string s = "{";
    bool first = true;
    for (const auto& [k, v] : kv) {
      s += (first ? "" : ",") + k + "=" + v;
      first = false;
    }
    return s + "}";
  }
  if (!n.IsScalar()) return "null";
  const std::string& t = n.Scalar();
  char* end = nullptr;
  const double x = std::strtod(t.c_str(), &end);
  if (n.Tag() != "!" && end != t.c_str() && *end == '\0' && std::isfinite(x)) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    return buf;
  }
  return "'" + t + "'";
}

// Sets the node at `p` in `doc` (creating maps on the way) to `value`.
void set_path(YAML::Node doc, const Path& p, const YAML::Node& value) {
  if (p.empty()) return;
  YAML::Node n = doc;
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    // (yaml-cpp: `a = b` on a Node writes into what `a` refers to; `reset`
    // rebinds. Here we mean to write into the copy.)
    if (!n[p[i].key].IsMap()) n[p[i].key] = YAML::Node(YAML::NodeType::Map);
    YAML::Node next = n[p[i].key];
    n.reset(next);
  }
  // A clone: assigning a node of the original document would merge the two
  // documents' node stores (yaml-cpp shares one store between nodes that
  // are linked), so every copy made for a swept value added itself to the
  // original's store and the next merge copied it all again: 200 values
  // took 4 s and 400 took 35.
  n[p.back().key] = YAML::Clone(value);
}

std::vector<std::string> split_dots(const std::string& s) {
  std::vector<std::string> out;
  std::string part;
  std::stringstream ss(s);
  while (std::getline(ss, part, '.')) out.push_back(part);
  if (!s.empty() && s.back() == '.') out.push_back("");
  return out;
}

std::string read_file(const std::string& path, std::string& why) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    why = "is a directory, not a campaign file";
    return {};
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    why = "cannot open the file";
    return {};
  }
  std::string text;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_file_bytes) {
      why =
          "file larger than " + std::to_string(max_file_bytes >> 20) + " MiB: not a campaign (a campaign is a few kB)";
      return {};
    }
  }
  return text;
}

bool by_position(const SpecError& a, const SpecError& b) {
  if (a.line != b.line) return a.line < b.line;
  if (a.column != b.column) return a.column < b.column;
  return a.message < b.message;
}

void sort_unique(std::vector<SpecError>& e) {
  std::stable_sort(e.begin(), e.end(), by_position);
  e.erase(std::unique(e.begin(), e.end(), [](const SpecError& a, const SpecError& b) { return a.str() == b.str(); }),
          e.end());
}

// SIGINT or SIGTERM under `grainpress run` (see the top of the file).
void check_interrupt(const std::string& file) {
  if (*gp::run::stop_flag() != 0)
    throw CampaignError(
        {SpecError{file, 1, 1, "(top level)", "interrupted while loading (SIGINT or SIGTERM): nothing was run"}});
}

// Stages 1 to 3 for one document; empty = valid.
std::vector<SpecError> check_document(const YAML::Node& doc, const CampaignSchema& schema, const std::string& file) {
  std::vector<SpecError> errors;
  check_structure(doc, Path{}, 0, file, errors, Location{});
  if (!errors.empty()) return errors;
  return schema.validate(doc, file);
}

}  // namespace

CampaignSpec load_campaign(const std::string& path) {
  const std::string file = path;
  auto fail = [&](int line, int col, const std::string& where, const std::string& msg) {
    throw CampaignError({SpecError{file, line, col, where, msg}});
  };

  std::string why;
  const std::string text = read_file(path, why);
  if (!why.empty()) fail(1, 1, "(top level)", why);

  // Stage 1: YAML syntax.
  std::vector<YAML::Node> docs;
  try {
    check_node_budget(text);
    docs = YAML::LoadAll(text);
  } catch (const BudgetExceeded& e) {
    const int line = e.mark.line >= 0 ? e.mark.line + 1 : 1, col = e.mark.column >= 0 ? e.mark.column + 1 : 1;
    fail(line, col, "(top level)", e.message);
  } catch (const YAML::ParserException& e) {
    const int line = e.mark.line >= 0 ? e.mark.line + 1 : 1, col = e.mark.column >= 0 ? e.mark.column + 1 : 1;
    fail(line, col, "(top level)", "YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    fail(1, 1, "(top level)", std::string("YAML error: ") + e.what());
  }
  if (docs.empty() || (docs.size() == 1 && docs[0].IsNull()))
    fail(1, 1, "(top level)",
         "the file is empty: expected a campaign (a mapping with name, scene, sweep, protocol, ...)");
  if (docs.size() > 1) {
    const Location l = location_of(docs[1], Location{});
    fail(l.line, l.column, "(top level)",
         "expected one YAML document, got " + std::to_string(docs.size()) + " (remove the '---' separators)");
  }
  const YAML::Node& doc = docs[0];

  // Stages 2 and 3: structure and schema.
  const CampaignSchema& schema = CampaignSchema::get();
  std::vector<SpecError> errors = check_document(doc, schema, file);
  if (!errors.empty()) {
    sort_unique(errors);
    throw CampaignError(std::move(errors));
  }

  // Stage 4: conversion and the checks a schema cannot express.
  std::error_code ec;
  const std::string dir = fs::absolute(fs::path(path), ec).parent_path().string();
  CampaignSpec c;
  c.file = file;
  c.dir = dir;
  Reader r(doc, schema, file, dir);
  r.top(c);
  const Variant base = r.variant();
  r.sweep(c, base);
  errors = std::move(r.errors);

  // sweep.parameters: each value is checked by putting it in place in a copy
  // of the document and running all stages on it; its errors point at the
  // value in the sweep.
  const Path params = P({"sweep", "parameters"});
  std::vector<std::pair<std::string, std::vector<YAML::Node>>> axes;  // key -> values
  std::vector<std::vector<Path>> value_paths;
  const YAML::Node pn = Reader(doc, schema, file, dir).node(params);
  // The document without sweep.parameters, cloned once: each value's copy
  // is a clone of this, not of the document with all the values in it.
  YAML::Node stripped = YAML::Clone(doc);
  if (pn.IsDefined()) stripped["sweep"].remove("parameters");
  if (pn.IsMap()) {
    static const std::set<std::string> fixed{"name", "description", "sweep", "share_trajectories", "checkpoint"};
    for (auto it = pn.begin(); it != pn.end(); ++it) {
      const std::string key = it->first.Scalar();
      const Path kp = child(params, key);
      Path target;
      for (const std::string& part : split_dots(key)) target = child(target, part);
      const YAML::Node sub = schema.at(target);
      if (key.empty() || fixed.count(target.front().key)) {
        const Location l = location_of(it->first, Location{});
        errors.push_back({file, l.line, l.column, to_string(kp),
                          "'" + key + "' cannot be swept (sweep eps_p, seeds and replicas directly; name, " +
                              "description, share_trajectories and checkpoint do not change results)"});
        continue;
      }
      if (!sub.IsDefined() ||
          std::any_of(target.begin(), target.end(), [](const PathStep& s) { return s.key.empty(); })) {
        const Location l = location_of(it->first, Location{});
        errors.push_back(
            {file, l.line, l.column, to_string(kp),
             "unknown parameter '" + key + "' (write the path of a field of this file, e.g. protocol.dt)"});
        continue;
      }
      std::vector<YAML::Node> values;
      std::vector<Path> vpaths;
      for (std::size_t i = 0; i < it->second.size(); ++i) {
        check_interrupt(file);
        const YAML::Node v = it->second[i];
        const Path vp = child(kp, static_cast<long>(i));
        const Location vl = lookup(doc, vp).where;
        YAML::Node copy = YAML::Clone(stripped);
        set_path(copy, target, v);
        std::vector<SpecError> sub_errors = check_document(copy, schema, file);
        if (sub_errors.empty()) {
          Reader rv(copy, schema, file, dir);
          rv.variant();
          sub_errors = std::move(rv.errors);
        }
        for (const SpecError& se : sub_errors)
          errors.push_back({file, vl.line, vl.column, to_string(vp),
                            (se.path == to_string(target) ? std::string() : "as " + se.path + ": ") + se.message});
        values.push_back(v);
        vpaths.push_back(vp);
      }
      axes.emplace_back(key, std::move(values));
      value_paths.push_back(std::move(vpaths));
    }
  }
  const bool one_at_a_time = r.string(P({"sweep", "combine"}), "product") == "one_at_a_time";
  if (one_at_a_time && axes.empty() && errors.empty())
    r.error(P({"sweep", "combine"}), "one_at_a_time needs sweep.parameters to vary"),
        errors.insert(errors.end(), r.errors.begin(), r.errors.end());
  if (!errors.empty()) {
    sort_unique(errors);
    throw CampaignError(std::move(errors));
  }

  // Variants: the base, then the product (or one parameter at a time).
  std::vector<std::vector<std::size_t>> combos;
  if (axes.empty()) {
    combos.push_back({});
  } else if (one_at_a_time) {
    combos.push_back(std::vector<std::size_t>(axes.size(), SIZE_MAX));
    for (std::size_t a = 0; a < axes.size(); ++a)
      for (std::size_t i = 0; i < axes[a].second.size(); ++i) {
        std::vector<std::size_t> cmb(axes.size(), SIZE_MAX);
        cmb[a] = i;
        combos.push_back(cmb);
      }
  } else {
    std::size_t total = 1;
    for (const auto& ax : axes) {
      total *= ax.second.size();
      if (total > max_variants) {
        const Location l = lookup(doc, params).where;
        throw CampaignError({SpecError{file, l.line, l.column, to_string(params),
                                       "more than " + std::to_string(max_variants) + " parameter combinations"}});
      }
    }
    for (std::size_t k = 0; k < total; ++k) {
      std::vector<std::size_t> cmb(axes.size());
      std::size_t rest = k;
      for (std::size_t a = axes.size(); a-- > 0;) {
        cmb[a] = rest % axes[a].second.size();
        rest /= axes[a].second.size();
      }
      combos.push_back(cmb);
    }
  }
  std::set<std::string> seen;
  for (const auto& cmb : combos) {
    check_interrupt(file);
    Variant v;
    if (cmb.empty() || std::all_of(cmb.begin(), cmb.end(), [](std::size_t i) { return i == SIZE_MAX; })) {
      v = base;
    } else {
      YAML::Node copy = YAML::Clone(stripped);
      for (std::size_t a = 0; a < axes.size(); ++a) {
        if (cmb[a] == SIZE_MAX) continue;
        Path target;
        for (const std::string& part : split_dots(axes[a].first)) target = child(target, part);
        set_path(copy, target, axes[a].second[cmb[a]]);
        v.overrides.emplace_back(axes[a].first, canonical_yaml(axes[a].second[cmb[a]]));
      }
      // Each value passed alone; together they may still clash (a stop phi
      // below a target given by another parameter, say).
      std::vector<SpecError> combo_errors = check_document(copy, schema, file);
      Reader rv(copy, schema, file, dir);
      if (combo_errors.empty()) {
        const std::vector<std::pair<std::string, std::string>> keep = v.overrides;
        v = rv.variant();
        v.overrides = keep;
        combo_errors = std::move(rv.errors);
      }
      if (!combo_errors.empty()) {
        std::size_t first = 0;
        while (cmb[first] == SIZE_MAX) ++first;
        const Path vp = value_paths[first][cmb[first]];
        const Location vl = lookup(doc, vp).where;
        std::string with;
        for (const auto& [k, val] : v.overrides) with += (with.empty() ? "" : ", ") + k + " = " + val;
        throw CampaignError(
            {SpecError{file, vl.line, vl.column, to_string(vp),
                       "with " + with + ": " + combo_errors.front().path + ": " + combo_errors.front().message}});
      }
    }
    // Identical variants (a value equal to the base's) would be identical jobs.
    CompactionJob probe{v.scene, 0, v.effects, v.model, v.protocol};
    std::string key = canonical(probe) + "|" + canonical(v.measure, 0.0) + "|targets";
    for (double t : v.measure.targets) key += " " + canonical(v.measure, t);  // measure strings name their target
    if (!seen.insert(key).second) continue;
    c.variants.push_back(std::move(v));
  }
  return c;
}

std::vector<SpecError> validate_campaign(const std::string& path) {
  try {
    load_campaign(path);
    return {};
  } catch (const CampaignError& e) {
    return e.errors;
  } catch (const std::exception& e) {
    // Not the file's fault (no schema, say), but say so in the same form.
    return {SpecError{path, 1, 1, "(top level)", std::string("cannot validate: ") + e.what()}};
  }
}

}  // namespace gp::campaign
