#pragma once
// grainpress run FILE [--db DB] [--workdir DIR] [--threads T]: run or resume a campaign.
#include <CLI/CLI.hpp>

namespace gp::cli {
void setup_run(CLI::App& app);
}
