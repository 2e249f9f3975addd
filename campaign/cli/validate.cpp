#include "campaign/cli/validate.hpp"

namespace gp::cli {

void setup_validate(CLI::App& app) {
  app.add_subcommand("validate", "(not built yet)");
}

}  // namespace gp::cli
