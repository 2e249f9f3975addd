#include "campaign/run/log.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <unistd.h>

#include <cstdlib>

namespace gp::run {

bool colour_allowed(int fd) {
  const char* no_color = std::getenv("NO_COLOR");
  if (no_color != nullptr && no_color[0] != '\0') return false;
  return isatty(fd) != 0;
}

std::shared_ptr<spdlog::logger> logger() {
  if (auto l = spdlog::get("campaign")) return l;
  // `automatic` also asks whether TERM names a colour terminal
  auto l = spdlog::stderr_color_mt("campaign",
                                   colour_allowed(2) ? spdlog::color_mode::automatic : spdlog::color_mode::never);
  l->set_level(spdlog::level::info);
  l->flush_on(spdlog::level::info);
  return l;
}

}  // namespace gp::run
