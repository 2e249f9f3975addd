#pragma once
// The "campaign" spdlog logger (STYLE.md 15): console (stderr) at info.
// Coloured only when stderr is a terminal and NO_COLOR (https://no-color.org)
// is unset or empty; set to anything else, no output has ANSI colour.
#include <memory>

#include <spdlog/spdlog.h>

namespace gp::run {
std::shared_ptr<spdlog::logger> logger();
// Whether output to file descriptor `fd` may be coloured: a terminal, and
// NO_COLOR unset or empty.
bool colour_allowed(int fd);
}  // namespace gp::run
