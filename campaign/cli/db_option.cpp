#include "campaign/cli/db_option.hpp"

#include <filesystem>
#include <stdexcept>
#include <vector>

#include "campaign/run/runner.hpp"
#include "campaign/spec/load_campaign.hpp"

namespace gp::cli {

std::string resolve_db(const std::string& db, const std::string& campaign_file) {
  namespace fs = std::filesystem;
  if (!db.empty()) {
    if (!fs::exists(db)) throw std::runtime_error("no database " + db);
    return db;
  }
  if (!campaign_file.empty()) {
    const auto c = campaign::load_campaign(campaign_file);
    const std::string p = run::default_db(run::default_workdir(c.name));
    if (!fs::exists(p))
      throw std::runtime_error("no database " + p + " (has `grainpress run " + campaign_file + "` run here?)");
    return p;
  }
  std::vector<std::string> found;
  if (fs::is_directory("grainpress-work"))
    for (const auto& e : fs::directory_iterator("grainpress-work"))
      if (fs::exists(e.path() / "results.sqlite")) found.push_back((e.path() / "results.sqlite").string());
  if (found.size() == 1) return found[0];
  throw std::runtime_error(found.empty() ? "no database in ./grainpress-work: give --db"
                                         : "several databases in ./grainpress-work: give --db or the campaign file");
}

}  // namespace gp::cli
