#pragma once
// A double as a JSON number: the shortest text that reads back to the same
// bits (std::to_chars; 0.408647 prints as 0.408647, not as %.17g's
// 0.40864699999999998), null if not finite (JSON has no NaN or infinity).
#include <charconv>
#include <cmath>
#include <string>

namespace gp::cli {

inline std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";
  char buf[32];  // the shortest form of a double is at most 24 characters
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, end);
}

}  // namespace gp::cli
