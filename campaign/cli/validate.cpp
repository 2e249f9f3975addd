// grainpress validate FILE...
// Checks each campaign file against schemas/campaign.schema.json and the
// rules the schema cannot express. Prints exactly "ok" (exit 0) when every
// file is valid, else every error, one per line, as
//   FILE:LINE:COL: FIELD: what was expected, what was found
// (exit 2). Never crashes on bad input: every failure is an error line.
#include "campaign/cli/validate.hpp"

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "campaign/spec/load_campaign.hpp"

namespace gp::cli {

namespace {

int run_validate(const std::vector<std::string>& files) {
  bool ok = true;
  for (const std::string& f : files) {
    for (const campaign::SpecError& e : campaign::validate_campaign(f)) {
      std::printf("%s\n", e.str().c_str());
      ok = false;
    }
  }
  if (ok) std::printf("ok\n");
  std::fflush(stdout);
  return ok ? 0 : 2;
}

}  // namespace

void setup_validate(CLI::App& app) {
  auto files = std::make_shared<std::vector<std::string>>();
  CLI::App* sub =
      app.add_subcommand("validate", "Check campaign files against the campaign schema; prints \"ok\" or the errors");
  // No ExistingFile check: a missing file is reported like any other error.
  sub->add_option("files", *files, "campaign YAML files")->required();
  sub->callback([files]() {
    int rc = 0;
    try {
      rc = run_validate(*files);
    } catch (const std::exception& e) {
      std::printf("grainpress validate: %s\n", e.what());
      rc = 2;
    }
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace gp::cli
