// grainpress: the one command. main only wires the subcommands; each lives
// in its own file under campaign/cli/.
#include <CLI/CLI.hpp>

#include "campaign/cli/md.hpp"
#include "campaign/cli/run.hpp"

int main(int argc, char** argv) {
  CLI::App app{"grainpress: compaction of elastic-plastic granular matter with a bonded particle model"};
  app.require_subcommand(1);
  gp::cli::setup_md(app);
  gp::cli::setup_run(app);
  CLI11_PARSE(app, argc, argv);
  return 0;
}
