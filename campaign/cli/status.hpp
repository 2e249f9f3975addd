#pragma once
// grainpress status [FILE] [--db DB]: every job with its state and progress.
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "campaign/store/store.hpp"

namespace gp::cli {
void setup_status(CLI::App& app);
// The ids of the jobs in the order status lists them (status.cpp: the run
// order): the plan of `campaign_file` if not empty, then every other job of
// the database in the order it was first planned.
std::vector<std::string> run_order(store::Store& db, const std::string& campaign_file);
}  // namespace gp::cli
