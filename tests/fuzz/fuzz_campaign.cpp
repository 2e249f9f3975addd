// The campaign loader on any bytes: it returns a CampaignSpec or throws
// CampaignError with located errors, and nothing else.
#include <cstdint>
#include <exception>

#include "campaign/spec/load_campaign.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = gp::fuzz::as_file(data, size);
  try {
    const gp::campaign::CampaignSpec c = gp::campaign::load_campaign(path);
    (void)c;
  } catch (const gp::campaign::CampaignError& e) {
    for (const gp::campaign::SpecError& s : e.errors)
      if (s.line < 1 || s.column < 1 || s.message.empty()) gp::fuzz::unexpected("load_campaign", s.str().c_str());
  } catch (const std::exception& e) {
    gp::fuzz::unexpected("load_campaign", e.what());
  }
  return 0;
}
