#include "campaign/spec/schema_check.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <valijson/adapters/yaml_cpp_adapter.hpp>

// valijson 1.0's uniqueItems check decrements an array iterator, which its
// yaml-cpp adapter does not offer (forward iterators only); without this it
// does not compile. The schema therefore has no uniqueItems (grainpress checks
// uniqueness itself), and this is never called.
namespace valijson::adapters {
inline YamlCppArrayValueIterator operator--(YamlCppArrayValueIterator) {
  throw std::logic_error("uniqueItems is not supported with the yaml-cpp adapter");
}
}  // namespace valijson::adapters

#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validation_results.hpp>
#include <valijson/validator.hpp>

#include "campaign/spec/load_campaign.hpp"

namespace gp::campaign {

struct CampaignSchema::Compiled {
  valijson::Schema schema;
};

// The schema is compiled in (campaign_schema.cpp.in), like the results
// schema: an installed binary, or one copied to a cluster node, validates and
// runs campaigns from any directory. GRAINPRESS_SCHEMA overrides it, for
// trying a changed schema without a rebuild; nothing else is looked up (no
// source tree, no path relative to the executable).
std::string schema_path() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("GRAINPRESS_SCHEMA"); env && *env) {
    std::error_code ec;
    if (!fs::is_regular_file(env, ec))
      throw std::runtime_error(std::string("GRAINPRESS_SCHEMA=") + env + ": no such file");
    return env;
  }
  return "";
}

namespace {
constexpr const char* kBuiltInName = "built-in campaign schema (schemas/campaign.schema.json)";
}  // namespace

const CampaignSchema& CampaignSchema::get() {
  static const CampaignSchema schema = [] {
    const std::string path = schema_path();
    return path.empty() ? CampaignSchema(campaign_schema_json(), kBuiltInName) : CampaignSchema(path);
  }();
  return schema;
}

namespace {
// Reads a whole schema file; errors name it.
std::string read_schema_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read the campaign schema");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw std::runtime_error(path + ": cannot read the campaign schema");
  return ss.str();
}
}  // namespace

CampaignSchema::CampaignSchema(const std::string& path) : CampaignSchema(read_schema_file(path), path) {}

CampaignSchema::CampaignSchema(std::string_view json, const std::string& name)
    : path_(name), compiled_(std::make_unique<Compiled>()) {
  try {
    root_ = YAML::Load(std::string(json));
    if (!root_.IsMap()) throw std::runtime_error("not a JSON object");
    valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
    valijson::adapters::YamlCppAdapter adapter(root_);
    parser.populateSchema(adapter, compiled_->schema);
  } catch (const std::exception& e) {
    throw std::runtime_error(name + ": cannot load the campaign schema: " + e.what());
  }
}

CampaignSchema::~CampaignSchema() = default;

YAML::Node CampaignSchema::resolve(YAML::Node s) const {
  // Internal references only ("#/definitions/x"); a few hops at most.
  for (int hop = 0; hop < 8 && s.IsMap() && s["$ref"]; ++hop) {
    const std::string ref = s["$ref"].as<std::string>();
    if (ref.rfind("#/", 0) != 0) break;
    YAML::Node t = root_;
    std::stringstream ss(ref.substr(2));
    std::string part;
    while (std::getline(ss, part, '/')) {
      if (!t.IsMap() || !t[part]) return YAML::Node(YAML::NodeType::Undefined);
      t.reset(t[part]);
    }
    s.reset(t);
  }
  return s;
}

namespace {
bool type_matches(const YAML::Node& branch, const YAML::Node& n) {
  if (!branch.IsMap() || !branch["type"] || !branch["type"].IsScalar()) return false;
  const std::string t = branch["type"].Scalar();
  return (t == "array" && n.IsSequence()) || (t == "object" && n.IsMap());
}
}  // namespace

YAML::Node CampaignSchema::at(const Path& p, const YAML::Node* doc, bool* chosen) const {
  YAML::Node s = resolve(root_);
  YAML::Node n = doc ? *doc : YAML::Node(YAML::NodeType::Undefined);
  // Picks the anyOf branch that fits the document's node.
  auto pick = [&](YAML::Node x, bool* picked) {
    if (picked) *picked = false;
    if (!x.IsMap() || !x["anyOf"] || !n.IsDefined()) return x;
    for (const auto& b : x["anyOf"])
      if (type_matches(resolve(b), n)) {
        if (picked) *picked = true;
        return resolve(b);
      }
    return x;
  };
  s.reset(pick(s, chosen));
  for (const PathStep& st : p) {
    if (!s.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    // Without a document to choose by, an anyOf is searched branch by branch.
    std::vector<YAML::Node> candidates;
    if (s["anyOf"])
      for (const auto& b : s["anyOf"]) candidates.push_back(resolve(b));
    else candidates.push_back(s);
    YAML::Node next(YAML::NodeType::Undefined);
    for (const YAML::Node& c : candidates) {
      if (st.index >= 0) {
        if (c["items"] && c["items"].IsMap()) next.reset(c["items"]);
      } else if (c["properties"] && c["properties"][st.key]) {
        next.reset(c["properties"][st.key]);
      } else if (c["additionalProperties"] && c["additionalProperties"].IsMap()) {
        next.reset(c["additionalProperties"]);
      }
      if (next.IsDefined()) break;
    }
    if (!next.IsDefined()) return next;
    // Follow the document too.
    YAML::Node dn(YAML::NodeType::Undefined);
    if (n.IsDefined()) {
      if (st.index >= 0 && n.IsSequence() && static_cast<std::size_t>(st.index) < n.size())
        dn = n[static_cast<std::size_t>(st.index)];
      else if (n.IsMap())
        for (auto it = n.begin(); it != n.end(); ++it)
          if (it->first.IsScalar() && it->first.Scalar() == (st.index >= 0 ? std::to_string(st.index) : st.key)) {
            dn.reset(it->second);
            break;
          }
    }
    n.reset(dn);
    s.reset(pick(resolve(next), chosen));
  }
  return s;
}

YAML::Node CampaignSchema::default_at(const Path& p) const {
  YAML::Node s = at(p);
  if (s.IsMap() && s["default"]) return s["default"];
  return YAML::Node(YAML::NodeType::Undefined);
}

namespace {

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

std::vector<std::string> types_of(const YAML::Node& s) {
  std::vector<std::string> t;
  if (!s["type"]) return t;
  if (s["type"].IsScalar()) return {s["type"].Scalar()};
  for (const auto& x : s["type"]) t.push_back(x.Scalar());
  return t;
}

std::string range_text(const YAML::Node& s) {
  std::string lo, hi;
  bool lo_open = false, hi_open = false;
  if (s["exclusiveMinimum"]) {
    lo = s["exclusiveMinimum"].Scalar();
    lo_open = true;
  } else if (s["minimum"]) lo = s["minimum"].Scalar();
  if (s["exclusiveMaximum"]) {
    hi = s["exclusiveMaximum"].Scalar();
    hi_open = true;
  } else if (s["maximum"]) hi = s["maximum"].Scalar();
  if (!lo.empty() && !hi.empty())
    return std::string(" in ") + (lo_open ? "(" : "[") + lo + ", " + hi + (hi_open ? ")" : "]");
  if (!lo.empty()) return (lo_open ? " > " : " >= ") + lo;
  if (!hi.empty()) return (hi_open ? " < " : " <= ") + hi;
  return "";
}

std::vector<std::string> property_names(const YAML::Node& s) {
  std::vector<std::string> names;
  if (s.IsMap() && s["properties"] && s["properties"].IsMap())
    for (const auto& kv : s["properties"]) names.push_back(kv.first.Scalar());
  return names;
}

}  // namespace

std::string CampaignSchema::expected(const YAML::Node& sub) const {
  // plural: "numbers in (0, 1)" for "a list of ..."
  struct Describe {
    const CampaignSchema& self;
    std::string operator()(YAML::Node s, bool plural) const {
      s.reset(self.resolve(s));
      if (!s.IsMap()) return plural ? "values" : "a value";
      if (s["anyOf"]) {
        std::vector<std::string> alts;
        for (const auto& b : s["anyOf"]) alts.push_back((*this)(b, plural));
        return join(alts, " or ");
      }
      if (s["enum"]) {
        std::vector<std::string> v;
        for (const auto& x : s["enum"]) v.push_back(x.Scalar());
        return (plural ? "names among " : "one of ") + join(v);
      }
      std::vector<std::string> parts;
      for (const std::string& t : types_of(s)) {
        const bool whole = s["multipleOf"] && s["multipleOf"].Scalar() == "1";
        if (t == "number" || t == "integer") {
          const bool integer = t == "integer" || whole;
          parts.push_back(
              std::string(integer ? (plural ? "integers" : "an integer") : (plural ? "numbers" : "a number")) +
              range_text(s));
        } else if (t == "string") {
          std::string x = plural ? "strings" : "a string";
          if (s["pattern"]) x += " of letters, digits, '_', '-' and '.'";
          if (s["minLength"] && s["minLength"].Scalar() != "0") x = plural ? "non-empty strings" : "a non-empty string";
          if (s["maxLength"]) x += " of at most " + s["maxLength"].Scalar() + " characters";
          parts.push_back(x);
        } else if (t == "boolean") {
          parts.push_back(plural ? "true or false values" : "true or false");
        } else if (t == "array") {
          std::string x;
          if (s["minItems"] && s["maxItems"] && s["minItems"].Scalar() == s["maxItems"].Scalar())
            x = (plural ? "lists of " : "a list of ") + s["minItems"].Scalar();
          else if (s["minItems"] && s["minItems"].Scalar() != "0") x = plural ? "non-empty lists" : "a non-empty list";
          else x = plural ? "lists" : "a list";
          if (s["items"]) x += " of " + (*this)(s["items"], true);
          parts.push_back(x);
        } else if (t == "object") {
          std::string x = plural ? "mappings" : "a mapping";
          const auto names = property_names(s);
          if (!names.empty()) x += " {" + join(names) + "}";
          parts.push_back(x);
        } else if (t == "null") {
          parts.push_back("nothing");
        }
      }
      if (parts.empty()) return plural ? "values" : "a value";
      return join(parts, " or ");
    }
  };
  return Describe{*this}(sub, false);
}

namespace {

// valijson's context ["<root>", "[sweep]", "[eps_p]", "[2]"] as a Path,
// indices where the document has a sequence.
Path context_to_path(const YAML::Node& doc, const std::vector<std::string>& ctx) {
  Path p;
  YAML::Node n = doc;
  for (std::size_t i = 1; i < ctx.size(); ++i) {
    std::string c = ctx[i];
    if (c.size() >= 2 && c.front() == '[' && c.back() == ']') c = c.substr(1, c.size() - 2);
    if (n.IsSequence()) {
      char* end = nullptr;
      const long idx = std::strtol(c.c_str(), &end, 10);
      if (end != c.c_str() && *end == '\0' && idx >= 0) {
        p = child(p, idx);
        n.reset(static_cast<std::size_t>(idx) < n.size() ? n[static_cast<std::size_t>(idx)] : YAML::Node());
        continue;
      }
    }
    p = child(p, c);
    YAML::Node next;
    if (n.IsMap())
      for (auto it = n.begin(); it != n.end(); ++it)
        if (it->first.IsScalar() && it->first.Scalar() == c) {
          next.reset(it->second);
          break;
        }
    n.reset(next);
  }
  return p;
}

bool starts_with(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

}  // namespace

namespace {

// Container types a subschema accepts ("array", "object"), anyOf included.
std::set<std::string> container_types(const YAML::Node& s) {
  std::set<std::string> t;
  if (!s.IsMap()) return t;
  if (s["anyOf"])
    for (const auto& b : s["anyOf"])
      for (const std::string& x : types_of(b)) t.insert(x);
  for (const std::string& x : types_of(s)) t.insert(x);
  return t;
}

}  // namespace

// valijson, in its weak-type mode, takes an empty list for a possible empty
// mapping and the other way round, and its yaml-cpp adapter then throws when
// asked for the members (or for a null's text). So empty containers and nulls
// are judged here, before it runs: the wrong kind, empty where at least one
// entry is needed, or nothing at all, is an error.
void CampaignSchema::check_empty(const YAML::Node& doc, const YAML::Node& n, const Path& p, const std::string& file,
                                 std::vector<SpecError>& out) const {
  if (n.IsNull() && !p.empty()) {
    // `key:` with nothing after it. No field of a campaign takes null, and
    // valijson's adapter throws when it reads a null as a string.
    const YAML::Node sub = at(p);
    if (!sub.IsDefined()) return;
    const Location where = lookup(doc, p).where;
    out.push_back(
        SpecError{file, where.line, where.column, to_string(p), "expected " + expected(sub) + ", got nothing"});
    return;
  }
  if (n.IsSequence() || n.IsMap()) {
    if (n.size() == 0) {
      bool branch = false;
      const YAML::Node sub = at(p, &doc, &branch);
      if (!sub.IsDefined()) return;                    // not in the schema: valijson reports the unknown key above it
      const YAML::Node holder = branch ? at(p) : sub;  // the anyOf itself, to name every form
      const std::set<std::string> types = container_types(holder);
      const bool seq = n.IsSequence();
      const Location where = lookup(doc, p).where;
      const bool wrong_kind = !types.count(seq ? "array" : "object");
      const bool needs_entries = seq ? (sub["minItems"] && sub["minItems"].Scalar() != "0")
                                     : (sub["minProperties"] && sub["minProperties"].Scalar() != "0") ||
                                           (sub["required"] && sub["required"].size() > 0);
      if (wrong_kind || needs_entries || (holder.IsMap() && holder["anyOf"])) {
        const auto names = property_names(sub);
        std::string msg;
        if (!seq && !wrong_kind && sub["minProperties"] && !names.empty() && !sub["required"])
          msg = "expected at least one of " + join(names) + ", got none";
        else msg = "expected " + expected(holder) + ", got " + describe_value(n);
        out.push_back(SpecError{file, where.line, where.column, to_string(p), msg});
      }
      return;
    }
    if (n.IsSequence()) {
      for (std::size_t i = 0; i < n.size(); ++i) check_empty(doc, n[i], child(p, static_cast<long>(i)), file, out);
    } else {
      for (auto it = n.begin(); it != n.end(); ++it)
        if (it->first.IsScalar()) check_empty(doc, it->second, child(p, it->first.Scalar()), file, out);
    }
  }
}

std::vector<SpecError> CampaignSchema::validate(const YAML::Node& doc, const std::string& file) const {
  std::vector<SpecError> out;
  check_empty(doc, doc, Path{}, file, out);
  if (!out.empty()) return out;
  valijson::Validator validator(valijson::Validator::kWeakTypes);
  valijson::ValidationResults results;
  valijson::adapters::YamlCppAdapter target(doc);
  bool valid = false;
  try {
    valid = validator.validate(compiled_->schema, target, &results);
  } catch (const std::exception& e) {
    // A corner of valijson's adapter not foreseen above: still an error
    // message, never a crash.
    out.push_back(SpecError{file, 1, 1, "(top level)", std::string("cannot check this document: ") + e.what()});
    return out;
  }
  if (valid) return out;

  auto add = [&](const Location& at, const Path& p, const std::string& msg) {
    out.push_back(SpecError{file, at.line, at.column, to_string(p), msg});
  };
  std::set<std::string> unknown_done;
  valijson::ValidationResults::Error e;
  std::vector<valijson::ValidationResults::Error> all;
  while (results.popError(e)) all.push_back(e);
  for (const auto& err : all) {
    const std::string& d = err.description;
    // Summaries of errors reported below them: the leaves say more.
    if (starts_with(d, "Failed to validate")) continue;
    const Path p = context_to_path(doc, err.context);
    const Lookup at = lookup(doc, p);
    bool branch = false;
    const YAML::Node sub = this->at(p, &doc, &branch);
    // The node fits one branch of an anyOf: a type complaint at this node
    // comes from another branch, and the branch that fits reports below.
    if (branch && starts_with(d, "Value type not permitted")) continue;
    const bool is_map = at.found && at.node.IsMap();
    const bool is_seq = at.found && at.node.IsSequence();

    if (starts_with(d, "Object contains a property that could not be validated")) {
      // valijson names the first unknown key only; name them all, each at its key.
      if (!is_map || !unknown_done.insert(to_string(p)).second) continue;
      const auto allowed = property_names(sub);
      for (auto it = at.node.begin(); it != at.node.end(); ++it) {
        const std::string key = it->first.IsScalar() ? it->first.Scalar() : std::string("?");
        if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
        add(location_of(it->first, at.where), child(p, key),
            "unknown key '" + key + "' (allowed: " + join(allowed) + ")");
      }
    } else if (starts_with(d, "Missing required property '")) {
      if (!is_map) continue;  // an empty list passes for an empty mapping: the type error says it
      const std::string key = d.substr(27, d.find('\'', 27) - 27);
      add(at.where, child(p, key), "required key '" + key + "' is missing");
    } else if (starts_with(d, "Object should have no")) {
      if (!is_map) continue;
      const auto names = property_names(sub);
      std::vector<std::string> given;
      for (auto it = at.node.begin(); it != at.node.end(); ++it) given.push_back(it->first.Scalar());
      const bool exactly_one = sub["minProperties"] && sub["maxProperties"] && sub["minProperties"].Scalar() == "1" &&
                               sub["maxProperties"].Scalar() == "1";
      std::string msg;
      if (names.empty()) msg = "expected a non-empty mapping, got " + describe_value(at.node);
      else
        msg = std::string(exactly_one ? "expected exactly one of " : "expected at least one of ") + join(names) +
              ", got " + (given.empty() ? std::string("none") : join(given));
      add(at.where, p, msg);
    } else if (starts_with(d, "Elements at indexes #")) {
      if (!is_seq) continue;
      long i = -1, j = -1;
      if (std::sscanf(d.c_str(), "Elements at indexes #%ld and #%ld", &i, &j) != 2 || j < 0 ||
          static_cast<std::size_t>(j) >= at.node.size())
        continue;
      const Lookup second = lookup(doc, child(p, j));
      add(second.where, child(p, j),
          "expected distinct entries, got " + describe_value(second.node) + " again (as in [" + std::to_string(i) +
              "])");
    } else if (starts_with(d, "Array should contain")) {
      if (!is_seq) continue;
      add(at.where, p, "expected " + expected(sub) + ", got " + describe_value(at.node));
    } else {
      // Type, range, enum, pattern, length: say what the schema accepts here.
      add(at.where, p, "expected " + expected(sub) + ", got " + describe_value(at.node));
    }
  }
  if (out.empty() && !all.empty()) {
    const Path p = context_to_path(doc, all.front().context);
    add(lookup(doc, p).where, p, all.front().description);
  }
  return out;
}

}  // namespace gp::campaign
