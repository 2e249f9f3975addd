#pragma once
// grainpress run: run a campaign file.
#include <CLI/CLI.hpp>

namespace gp::cli {
void setup_run(CLI::App& app);
}
