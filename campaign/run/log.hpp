#pragma once
// The "campaign" spdlog logger (STYLE.md 15): console (stderr) at info.
#include <memory>

#include <spdlog/spdlog.h>

namespace gp::run {
std::shared_ptr<spdlog::logger> logger();
}
