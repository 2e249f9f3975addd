#pragma once
// The campaign JSON Schema at run time: loaded once from
// schemas/campaign.schema.json (JSON is YAML, so yaml-cpp reads it and
// valijson's yaml-cpp adapter validates with it), and valijson's reports
// translated into located "expected ..., got ..." errors.
#include <yaml-cpp/yaml.h>

#include <memory>
#include <string>
#include <vector>

#include "campaign/spec/spec_error.hpp"
#include "campaign/spec/yaml_path.hpp"

namespace gp::campaign {

class CampaignSchema {
 public:
  // The process-wide schema (loaded on first use; throws std::runtime_error
  // if it cannot be found or parsed).
  static const CampaignSchema& get();
  explicit CampaignSchema(const std::string& path);
  ~CampaignSchema();

  // Validates `doc` and returns its errors, located in `file`.
  std::vector<SpecError> validate(const YAML::Node& doc, const std::string& file) const;

  // The subschema for a path (following properties, items, $ref, and of an
  // anyOf the branch whose type matches the document's node there, when a
  // document is given), or an undefined node if the schema does not define
  // that path. `chosen` says whether an anyOf branch was picked at the end.
  YAML::Node at(const Path& p, const YAML::Node* doc = nullptr, bool* chosen = nullptr) const;
  // The "default" of the field at `p` (undefined node if it has none).
  YAML::Node default_at(const Path& p) const;
  // "a number in (0, 10]", "one of r0, r_eq", ...: what the subschema accepts.
  std::string expected(const YAML::Node& subschema) const;

  const std::string& path() const { return path_; }
  const YAML::Node& root() const { return root_; }

 private:
  YAML::Node resolve(YAML::Node s) const;  // follows $ref
  void check_empty(const YAML::Node& doc, const YAML::Node& n, const Path& p, const std::string& file,
                   std::vector<SpecError>& out) const;
  std::string path_;
  YAML::Node root_;
  struct Compiled;
  std::unique_ptr<Compiled> compiled_;
};

}  // namespace gp::campaign
