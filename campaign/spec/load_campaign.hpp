#pragma once
// Reading a campaign file: YAML syntax, then the JSON Schema
// (schemas/campaign.schema.json, loaded at run time), then the checks a
// schema cannot express, then conversion into a CampaignSpec with every
// default filled in.
#include <string>
#include <vector>

#include "campaign/spec/campaign_spec.hpp"
#include "campaign/spec/spec_error.hpp"

namespace gp::campaign {

// Throws CampaignError (all errors, sorted by position) if the file is not a
// valid campaign; never anything else for bad input.
CampaignSpec load_campaign(const std::string& path);

// The errors of a campaign file; empty when it is valid.
std::vector<SpecError> validate_campaign(const std::string& path);

// Where the schema is read from: $GRAINPRESS_SCHEMA if set and not empty, else
// "" for the built-in copy (compiled in; no source tree is looked up). Throws
// std::runtime_error if $GRAINPRESS_SCHEMA names no file.
std::string schema_path();

}  // namespace gp::campaign
