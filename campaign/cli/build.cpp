#include "campaign/cli/build.hpp"

namespace gp::cli {

void setup_build(CLI::App& app) {
  app.add_subcommand("build", "(not built yet)");
}

}  // namespace gp::cli
