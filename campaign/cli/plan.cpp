// grainpress plan FILE [--db DB] [--no-probe] [--threads N]
// Expands the campaign into its job graph (campaign/plan/plan.hpp) and
// prints one line per job: id, kind, parent, seed, eps_p, target phi,
// particles, memory, per-edge strain to the stop, particle-steps and the
// wall time at the cost of a particle-step on this machine, then a line
// "cost: N ns per particle-step, <where the figure came from>" and the
// totals. The cost (campaign/plan/cost.hpp): from the database's finished
// compactions of this campaign (--db, default the run's
// ./grainpress-work/<name>/results.sqlite, opened read-only), else from a
// probe of a few seconds on this machine (--threads as `grainpress run`
// would use), else (--no-probe, or a probe that fails: the reason is
// printed) the default figure, said to be unmeasured. Writes nothing.
// Exit 2 on a bad campaign (errors as `grainpress validate` prints them),
// a --db that does not exist or a database that cannot be read.
#include "campaign/cli/plan.hpp"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "campaign/plan/cost.hpp"
#include "campaign/plan/plan.hpp"
#include "campaign/run/runner.hpp"
#include "campaign/spec/load_campaign.hpp"

namespace gp::cli {

namespace {

struct PlanOptions {
  std::string file;
  std::string db;  // empty: the run's default, if it exists
  bool no_probe = false;
  int threads = 0;
};

int run_plan(const PlanOptions& o) {
  namespace fs = std::filesystem;
  const campaign::CampaignSpec c = campaign::load_campaign(o.file);
  campaign::Plan plan = campaign::make_plan(c);
  std::string db = o.db;
  if (!db.empty() && !fs::is_regular_file(db)) throw std::runtime_error("--db " + db + ": no such database file");
  if (db.empty()) {
    const std::string d = run::default_db(run::default_workdir(c.name));
    if (fs::is_regular_file(d)) db = d;
  }
  std::optional<campaign::Cost> cost;
  std::string none;  // why the database gave no figure
  if (!db.empty()) {
    store::Store s = store::Store::open(db, store::OpenMode::read_only);
    cost = campaign::cost_from_db(s, c.name, db);
    if (!cost) none = " (no finished compaction of campaign " + c.name + " in DB " + db + ")";
  }
  if (!cost && o.no_probe) {
    cost = campaign::default_cost();
    cost->source += " (--no-probe)" + none;
  }
  if (!cost) {
    campaign::ProbeOptions po;
    po.threads = o.threads;
    try {
      cost = campaign::probe_cost(c, plan, po);
      cost->source += none;
    } catch (const std::exception& e) {
      // The plan stands without a measured cost (the run would meet the same problem and say so).
      cost = campaign::default_cost();
      cost->source += std::string(" (the probe failed: ") + e.what() + ")" + none;
    }
  }
  campaign::apply_cost(plan, *cost);
  campaign::print_plan(c, plan, std::cout);
  std::cout.flush();
  return 0;
}

}  // namespace

void setup_plan(CLI::App& app) {
  auto o = std::make_shared<PlanOptions>();
  CLI::App* sub = app.add_subcommand("plan", "Print the job graph of a campaign with particle counts, memory and cost");
  sub->add_option("file", o->file, "campaign YAML file")->required();
  sub->add_option("--db", o->db,
                  "results database whose finished compactions give the cost (default: "
                  "./grainpress-work/<name>/results.sqlite, as `grainpress run`, if it exists)");
  sub->add_flag("--no-probe", o->no_probe,
                "without finished jobs in the database, use the default cost figure instead of timing a probe");
  sub->add_option("--threads", o->threads, "OpenMP threads of the probe (default: as `grainpress run`)")
      ->check(CLI::PositiveNumber);
  sub->callback([o]() {
    int rc = 0;
    try {
      rc = run_plan(*o);
    } catch (const campaign::CampaignError& e) {
      for (const campaign::SpecError& s : e.errors) std::fprintf(stderr, "%s\n", s.str().c_str());
      rc = 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "grainpress plan: %s\n", e.what());
      rc = 2;
    }
    if (rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace gp::cli
