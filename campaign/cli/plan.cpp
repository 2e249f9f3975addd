// grainpress plan FILE
// Expands the campaign into its job graph (campaign/plan/plan.hpp) and
// prints one line per job: id, kind, parent, seed, eps_p, target phi,
// particles, memory, per-edge strain to the stop, particle-steps and the
// wall time at this machine's measured speed. Writes nothing. Exit 2 on a
// bad campaign (errors as `grainpress validate` prints them).
#include "campaign/cli/plan.hpp"

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "campaign/plan/plan.hpp"
#include "campaign/spec/load_campaign.hpp"

namespace gp::cli {

namespace {

struct PlanOptions {
  std::string file;
};

int run_plan(const PlanOptions& o) {
  const campaign::CampaignSpec c = campaign::load_campaign(o.file);
  const campaign::Plan plan = campaign::make_plan(c);
  campaign::print_plan(c, plan, std::cout);
  std::cout.flush();
  return 0;
}

}  // namespace

void setup_plan(CLI::App& app) {
  auto o = std::make_shared<PlanOptions>();
  CLI::App* sub = app.add_subcommand("plan", "Print the job graph of a campaign with particle counts, memory and cost");
  sub->add_option("file", o->file, "campaign YAML file")->required();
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
