#include "campaign/cli/measure.hpp"

namespace gp::cli {

void setup_measure(CLI::App& app) {
  app.add_subcommand("measure", "(not built yet)");
}

}  // namespace gp::cli
