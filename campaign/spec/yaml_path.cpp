#include "campaign/spec/yaml_path.hpp"

#include <cctype>

namespace gp::campaign {

Path child(Path p, const std::string& key) {
  p.push_back(PathStep{key, -1});
  return p;
}

Path child(Path p, long index) {
  p.push_back(PathStep{std::string(), index});
  return p;
}

namespace {
bool plain_key(const std::string& k) {
  if (k.empty()) return false;
  for (unsigned char c : k)
    if (!(std::isalnum(c) || c == '_' || c == '-')) return false;
  return true;
}
}  // namespace

std::string to_string(const Path& p) {
  if (p.empty()) return "(top level)";
  std::string s;
  for (const PathStep& st : p) {
    if (st.index >= 0) {
      s += "[" + std::to_string(st.index) + "]";
    } else if (plain_key(st.key)) {
      s += (s.empty() ? "" : ".") + st.key;
    } else {
      s += "['" + st.key + "']";
    }
  }
  return s;
}

Location location_of(const YAML::Node& n, Location fallback) {
  if (!n.IsDefined()) return fallback;
  const YAML::Mark m = n.Mark();
  if (m.line < 0 || m.column < 0) return fallback;
  return Location{m.line + 1, m.column + 1};
}

Lookup lookup(const YAML::Node& root, const Path& p) {
  Lookup r;
  r.node.reset(root);
  r.where = location_of(root, Location{});
  r.key_where = r.where;
  r.found = true;
  for (const PathStep& st : p) {
    YAML::Node next;
    bool ok = false;
    Location key_where = r.where;
    if (st.index >= 0 && r.node.IsSequence()) {
      if (static_cast<std::size_t>(st.index) < r.node.size()) {
        next.reset(r.node[static_cast<std::size_t>(st.index)]);
        ok = true;
      }
    } else if (r.node.IsMap()) {
      const std::string key = st.index >= 0 ? std::to_string(st.index) : st.key;
      for (auto it = r.node.begin(); it != r.node.end(); ++it) {
        if (it->first.IsScalar() && it->first.Scalar() == key) {
          next.reset(it->second);
          key_where = location_of(it->first, r.where);
          ok = true;
          break;
        }
      }
    }
    if (!ok) {
      r.found = false;
      return r;
    }
    r.via_key = st.index < 0;
    if (r.via_key) r.key_where = key_where;
    // A null value (`key:` with nothing after it) has the mark of whatever
    // token follows; its key is where the user looks.
    r.where = next.IsNull() && r.via_key ? key_where : location_of(next, r.where);
    r.node.reset(next);
  }
  return r;
}

std::string describe_value(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsMap()) return n.size() == 0 ? "an empty mapping" : "a mapping";
  if (n.IsSequence()) return n.size() == 0 ? "an empty list" : "a list";
  std::string s = n.Scalar();
  std::string out;
  for (unsigned char c : s) {
    if (out.size() >= 40) {
      out += "...";
      break;
    }
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return "'" + out + "'";
}

}  // namespace gp::campaign
