#pragma once
// grainpress status [FILE] [--db DB]: every job with its state and progress.
#include <CLI/CLI.hpp>

namespace gp::cli {
void setup_status(CLI::App& app);
}
