#pragma once
// grainpress plan FILE: the job graph of a campaign, with costs.
#include <CLI/CLI.hpp>

namespace gp::cli {
void setup_plan(CLI::App& app);
}
