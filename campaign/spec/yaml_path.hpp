#pragma once
// Field paths in a YAML document ("sweep.eps_p[2]") and the nodes they name,
// shared by the schema check and the conversion so that every error points
// at the line and column of the field it is about.
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace gp::campaign {

// One step of a path: a map key or a sequence index.
struct PathStep {
  std::string key;  // map key (when index < 0)
  long index = -1;  // sequence index
};
using Path = std::vector<PathStep>;

Path child(Path p, const std::string& key);
Path child(Path p, long index);
// "sweep.eps_p[2]", "sweep.parameters['protocol.dt'][0]"; "(top level)" if empty.
std::string to_string(const Path& p);

// Where a node is in its file, 1-based; keys of null values and missing
// marks fall back to the enclosing key or node.
struct Location {
  int line = 1, column = 1;
};
Location location_of(const YAML::Node& n, Location fallback);

// Follows `p` from `root`; on the way records the location of the deepest
// node reached. `found` says whether the whole path exists. `key_location`
// is the location of the last map key on the path (for unknown keys, and for
// null values, whose own mark is unreliable).
struct Lookup {
  YAML::Node node;
  bool found = false;
  Location where, key_where;
  bool via_key = false;
};
Lookup lookup(const YAML::Node& root, const Path& p);

// The text of a node for "got ...": 'abc' for a scalar (shortened), "a
// mapping", "a list", "an empty list", "nothing".
std::string describe_value(const YAML::Node& n);

}  // namespace gp::campaign
