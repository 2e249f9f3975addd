// The campaign schema compiled into the binary (campaign_schema.cpp.in) and
// the GRAINPRESS_SCHEMA override (issue 23). tests/install_prefix.sh checks
// the same from an installed binary with no source tree.
#include <catch2/catch.hpp>

#include <stdlib.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "campaign/spec/load_campaign.hpp"
#include "campaign/spec/schema_check.hpp"

namespace {
std::string read_source_schema() {
  std::ifstream in(std::string(GP_SOURCE_DIR) + "/schemas/campaign.schema.json", std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST_CASE("The built-in campaign schema is schemas/campaign.schema.json byte for byte", "[spec]") {
  const std::string file = read_source_schema();
  REQUIRE(!file.empty());
  CHECK(gp::campaign::campaign_schema_json() == file);
}

TEST_CASE("Without GRAINPRESS_SCHEMA the schema is the built-in one - a GRAINPRESS_SCHEMA naming no file is an error",
          "[spec]") {
  const char* env = std::getenv("GRAINPRESS_SCHEMA");
  const std::string saved = env ? env : "";
  unsetenv("GRAINPRESS_SCHEMA");
  CHECK(gp::campaign::schema_path().empty());
  setenv("GRAINPRESS_SCHEMA", "", 1);  // empty counts as unset
  CHECK(gp::campaign::schema_path().empty());
  setenv("GRAINPRESS_SCHEMA", "/nonexistent/campaign.schema.json", 1);
  CHECK_THROWS_WITH(gp::campaign::schema_path(),
                    Catch::Matchers::Contains("GRAINPRESS_SCHEMA=/nonexistent/campaign.schema.json: no such file"));
  if (env) setenv("GRAINPRESS_SCHEMA", saved.c_str(), 1);
  else unsetenv("GRAINPRESS_SCHEMA");
}

TEST_CASE("A campaign schema that is not JSON is an error naming it", "[spec]") {
  try {
    gp::campaign::CampaignSchema("{\"type\": ", "broken.json");
    FAIL("no error");
  } catch (const std::runtime_error& e) {
    CHECK_THAT(e.what(), Catch::Matchers::StartsWith("broken.json: cannot load the campaign schema"));
  }
  try {
    gp::campaign::CampaignSchema("[1, 2]", "list.json");
    FAIL("no error");
  } catch (const std::runtime_error& e) {
    CHECK_THAT(e.what(), Catch::Matchers::StartsWith("list.json: cannot load the campaign schema"));
  }
}

TEST_CASE("A missing campaign schema file is an error naming it", "[spec]") {
  CHECK_THROWS_WITH(gp::campaign::CampaignSchema(std::string("/nonexistent/campaign.schema.json")),
                    Catch::Matchers::StartsWith("/nonexistent/campaign.schema.json: cannot read the campaign schema"));
}
