#pragma once
// grainpress build.
#include <CLI/CLI.hpp>

namespace gp::cli {
void setup_build(CLI::App& app);
}
