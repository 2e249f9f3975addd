#pragma once
// grainpress measure.
#include <CLI/CLI.hpp>

namespace gp::cli {
void setup_measure(CLI::App& app);
}
