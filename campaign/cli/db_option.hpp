#pragma once
// Which results database status/query/export open: --db if given, else the
// run's default for a campaign file (./grainpress-work/<name>/results.sqlite),
// else the only ./grainpress-work/*/results.sqlite there is.
#include <string>

namespace gp::cli {
// Throws std::runtime_error when it cannot decide.
std::string resolve_db(const std::string& db, const std::string& campaign_file);
}  // namespace gp::cli
