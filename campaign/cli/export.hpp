#pragma once
// grainpress export --job ID [--target PHI] --out FILE.dump: a snapshot for OVITO.
#include <CLI/CLI.hpp>

namespace gp::cli {
void setup_export(CLI::App& app);
}
