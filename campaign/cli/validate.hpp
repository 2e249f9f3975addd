#pragma once
// grainpress validate.
#include <CLI/CLI.hpp>

namespace gp::cli {
void setup_validate(CLI::App& app);
}
