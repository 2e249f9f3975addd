#pragma once
// grainpress md: run the full model on a LAMMPS data file.
#include <CLI/CLI.hpp>

namespace gp::cli {
void setup_md(CLI::App& app);
}
