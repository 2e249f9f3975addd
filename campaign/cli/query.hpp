#pragma once
// grainpress query "SQL" [--db DB] [--csv|--json]: one read-only statement.
#include <CLI/CLI.hpp>

namespace gp::cli {
void setup_query(CLI::App& app);
}
