// grainpress status [FILE] [--db DB] [--json]
// One line per job: id, kind, status, eps_p, seed, attempts, wall time, and
// its progress (compaction: last stored step, strain, phi, P/E_eff; failed:
// the error; a waiting branch of a shared trajectory, and where a branch
// started). Reads the database read-only, so it works while a run writes
// (it takes no run lock). Only the jobs of a current plan: a job retired by
// `run --replace-plan` (in no campaign's plan) is counted, not listed.
// Jobs are listed in the order `grainpress run` takes them (issue 23, item
// 8): given the campaign FILE, its plan's order (the scheduler walks
// plan.jobs: builds, then each compaction, trunk before its branches, and
// its measurements), then any job of another campaign in the database; with
// --db only, the order the jobs were first planned in (the jobs table's
// rowid: a submit inserts them in plan order), which is the run order
// unless a later edit added jobs (added ones come last). Re-planning needs
// the file, so status reads it when given rather than storing an order
// column in the database.
#include "campaign/cli/status.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "campaign/cli/db_option.hpp"
#include "campaign/cli/format.hpp"
#include "campaign/plan/plan.hpp"
#include "campaign/spec/load_campaign.hpp"
#include "campaign/store/store.hpp"

namespace gp::cli {

namespace {

struct StatusOptions {
  std::string file, db;
  bool json = false;
};

}  // namespace

std::vector<std::string> run_order(store::Store& db, const std::string& campaign_file) {
  std::vector<std::string> order;
  std::map<std::string, std::size_t> seen;
  if (!campaign_file.empty())
    for (const campaign::PlannedJob& j : campaign::make_plan(campaign::load_campaign(campaign_file)).jobs)
      if (seen.emplace(j.id, order.size()).second) order.push_back(j.id);
  for (const auto& r : db.query("SELECT id FROM jobs ORDER BY rowid").rows)
    if (seen.emplace(r[0].value, order.size()).second) order.push_back(r[0].value);
  return order;
}

namespace {

int run_status(const StatusOptions& o) {
  store::Store db = store::Store::open(resolve_db(o.db, o.file), store::OpenMode::read_only);
  std::map<std::string, std::size_t> rank;
  for (const std::string& id : run_order(db, o.file)) rank.emplace(id, rank.size());
  const auto position = [&rank](const std::string& id) {
    const auto it = rank.find(id);
    return it == rank.end() ? rank.size() : it->second;
  };
  if (o.json) {
    // program_version (schema 3): the build of the job's last attempt; null before it ran or in an older database
    const std::string version =
        db.has_column("jobs", "program_version") ? "j.program_version" : "NULL AS program_version";
    store::QueryResult r = db.query(
        "SELECT j.id, j.kind, j.status, j.eps_p, j.seed, j.attempts, j.wall_seconds, j.particle_steps, j.error, "
        "j.branched_from, j.branch_step, " +
        version +
        ", "
        "t.step, t.strain, t.phi, t.p_over_eeff FROM jobs j LEFT JOIN timeseries t ON t.job_id = j.id AND t.step = "
        "(SELECT MAX(step) FROM timeseries WHERE job_id = j.id) "
        "WHERE EXISTS (SELECT 1 FROM campaign_jobs cj WHERE cj.job_id = j.id) ORDER BY j.rowid");
    std::stable_sort(r.rows.begin(), r.rows.end(),
                     [&](const std::vector<store::Cell>& a, const std::vector<store::Cell>& b) {
                       return position(a[0].value) < position(b[0].value);
                     });
    std::printf("%s\n", to_json(r).c_str());
    return 0;
  }
  // Last row of each compaction.
  const store::QueryResult last = db.query(
      "SELECT t.job_id, t.step, t.strain, t.phi, t.p_over_eeff FROM timeseries t "
      "JOIN (SELECT job_id, MAX(step) AS s FROM timeseries GROUP BY job_id) m ON m.job_id = t.job_id AND m.s = t.step");
  std::map<std::string, std::string> progress;
  for (const auto& r : last.rows) {
    char b[160];
    std::snprintf(b, sizeof b, "step %s strain %.4f phi %.4f P/E_eff %.3e", r[1].value.c_str(), std::stod(r[2].value),
                  r[3].type == store::Cell::null ? 0.0 : std::stod(r[3].value), std::stod(r[4].value));
    progress[r[0].value] = b;
  }
  std::size_t counts[6] = {};
  std::printf("%-16s %-8s %-11s %8s %5s %4s %9s  %s\n", "id", "kind", "status", "eps_p", "seed", "att", "wall",
              "progress");
  std::vector<store::JobInfo> current = db.current_jobs();
  std::stable_sort(current.begin(), current.end(), [&](const store::JobInfo& a, const store::JobInfo& b) {
    return position(a.row.id) < position(b.row.id);
  });
  const std::size_t retired = db.all_jobs().size() - current.size();
  for (const store::JobInfo& j : current) {
    counts[int(j.status)]++;
    char eps[32] = "-";
    if (j.row.eps_p) std::snprintf(eps, sizeof eps, "%.4g", *j.row.eps_p);
    std::string prog = progress.count(j.row.id) ? progress[j.row.id] : "";
    if (j.status == store::JobStatus::waiting)
      prog = "waiting for the trunk of its shared trajectory to reach its eps_p" + (prog.empty() ? "" : "; " + prog);
    if (j.branched_from && j.branch_step)
      prog += (prog.empty() ? "" : "; ") +
              ("branched from " + *j.branched_from + " at step " + std::to_string(*j.branch_step));
    if (j.error) prog += (prog.empty() ? "" : "; ") + ("error: " + *j.error);
    std::printf("%-16s %-8s %-11s %8s %5lld %4lld %8.1fs  %s\n", j.row.id.c_str(),
                std::string(store::to_string(j.row.kind)).c_str(), std::string(store::to_string(j.status)).c_str(), eps,
                static_cast<long long>(j.row.seed.value_or(0)), static_cast<long long>(j.attempts), j.wall_seconds,
                prog.c_str());
  }
  std::printf("%zu pending, %zu running, %zu interrupted, %zu done, %zu failed, %zu waiting\n", counts[0], counts[1],
              counts[2], counts[3], counts[4], counts[5]);
  if (retired > 0)
    std::printf("%zu retired job(s) not shown (no longer in any campaign's plan; their rows stay in the tables)\n",
                retired);
  return 0;
}

}  // namespace

void setup_status(CLI::App& app) {
  auto o = std::make_shared<StatusOptions>();
  CLI::App* sub = app.add_subcommand("status", "Show every job of a results database with its state and progress");
  sub->add_option("file", o->file, "campaign YAML file (finds its default database)");
  sub->add_option("--db", o->db, "results database");
  sub->add_flag("--json", o->json, "one JSON array instead of text");
  sub->callback([o]() {
    try {
      run_status(*o);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "grainpress status: %s\n", e.what());
      throw CLI::RuntimeError(2);
    }
  });
}

}  // namespace gp::cli
