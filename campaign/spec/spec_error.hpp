#pragma once
// An error in a campaign file, located by file, line and column (1-based) and
// by the path of the field ("sweep.eps_p[2]"), with what was expected:
//   campaigns/x.yaml:12:5: sweep.eps_p[2]: expected a number in (0, 10], got 'abc'
#include <stdexcept>
#include <string>
#include <vector>

namespace gp::campaign {

struct SpecError {
  std::string file;
  int line = 1, column = 1;  // 1-based
  std::string path;          // field path; "(top level)" for the document itself
  std::string message;
  std::string str() const {
    return file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + path + ": " + message;
  }
};

// Thrown by load_campaign with every error found (at least one).
struct CampaignError : std::runtime_error {
  std::vector<SpecError> errors;
  explicit CampaignError(std::vector<SpecError> e)
      : std::runtime_error(e.empty() ? std::string("invalid campaign") : e.front().str()), errors(std::move(e)) {}
};

}  // namespace gp::campaign
