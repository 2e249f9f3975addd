#include "campaign/cli/run.hpp"

#include <cstdio>
#include <memory>
#include <string>

namespace gp::cli {

void setup_run(CLI::App& app) {
  auto file = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand("run", "Run (or resume) every pending job of a campaign");
  sub->add_option("file", *file, "campaign YAML file")->required()->check(CLI::ExistingFile);
  sub->callback([file]() { std::printf("grainpress run %s: nothing to run yet (the campaign engine is not built)\n", file->c_str()); });
}

}  // namespace gp::cli
