#include "campaign/run/log.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace gp::run {

std::shared_ptr<spdlog::logger> logger() {
  if (auto l = spdlog::get("campaign")) return l;
  auto l = spdlog::stderr_color_mt("campaign");
  l->set_level(spdlog::level::info);
  l->flush_on(spdlog::level::info);
  return l;
}

}  // namespace gp::run
