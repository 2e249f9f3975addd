#include "campaign/cli/options.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace gp::cli {

namespace {
std::string show(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", x);
  return buf;
}
}  // namespace

CLI::Validator finite_range(double lo, double hi, bool lo_open) {
  const double max = std::numeric_limits<double>::max();
  std::string what = "a finite number";
  if (lo_open && lo == 0.0 && hi == max) what += " > 0";
  else if (lo == 0.0 && hi == max) what += " >= 0";
  else if (lo != -max || hi != max) what += (lo_open ? " in (" : " in [") + show(lo) + ", " + show(hi) + "]";
  return CLI::Validator(
      [lo, hi, lo_open, what](std::string& text) -> std::string {
        const char* begin = text.c_str();
        char* end = nullptr;
        errno = 0;
        const double x = std::strtod(begin, &end);
        const bool parsed = end != begin && *end == '\0' && errno != ERANGE;
        if (!parsed || !std::isfinite(x) || (lo_open ? !(x > lo) : !(x >= lo)) || !(x <= hi))
          return "value '" + text + "' is not " + what;
        return std::string();
      },
      what);
}

CLI::Validator count(std::uint64_t lo, std::uint64_t hi) {
  const std::string what = "a whole number from " + std::to_string(lo) + " to " + std::to_string(hi);
  return CLI::Validator(
      [lo, hi, what](std::string& text) -> std::string {
        const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
        errno = 0;
        const unsigned long long n = digits ? std::strtoull(text.c_str(), nullptr, 10) : 0;
        if (!digits || errno == ERANGE || n < lo || n > hi) return "value '" + text + "' is not " + what;
        return std::string();
      },
      what);
}

void require_finite(const std::string& quantity, double value, const std::string& cause) {
  if (!std::isfinite(value)) throw std::runtime_error(quantity + " is " + show(value) + ": " + cause);
}

}  // namespace gp::cli
