// grainpress: the one command. main only wires the subcommands; each lives
// in its own file under campaign/cli/ (an options struct, setup_x, run_x).
// `grainpress --version` prints "grainpress <version_string()>" and exits 0.
#include <CLI/CLI.hpp>

#include "campaign/cli/build.hpp"
#include "campaign/cli/conventions.hpp"
#include "campaign/cli/export.hpp"
#include "campaign/cli/md.hpp"
#include "campaign/cli/measure.hpp"
#include "campaign/cli/plan.hpp"
#include "campaign/cli/query.hpp"
#include "campaign/cli/run.hpp"
#include "campaign/cli/status.hpp"
#include "campaign/cli/validate.hpp"
#include "core/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"grainpress: compaction of elastic-plastic granular matter with a bonded particle model"};
  // the build's provenance (core/version.hpp): the string checkpoints and dumps carry
  app.set_version_flag("--version", "grainpress " + gp::version_string());
  app.require_subcommand(1);
  gp::cli::setup_conventions(app);  // before the subcommands: they inherit the defaults shown by --help
  gp::cli::setup_md(app);
  gp::cli::setup_build(app);
  gp::cli::setup_measure(app);
  gp::cli::setup_validate(app);
  gp::cli::setup_plan(app);
  gp::cli::setup_run(app);
  gp::cli::setup_status(app);
  gp::cli::setup_query(app);
  gp::cli::setup_export(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a subcommand's own status, its message already printed
  } catch (const CLI::ParseError& e) {
    // --help (status 0) or a usage error: every usage error exits 2, the
    // status of every other bad input (runner.hpp, validate.cpp), naming its cause
    return gp::cli::exit_usage(app, e);
  }
  return 0;
}
