#include "campaign/run/progress.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>

#include "campaign/run/log.hpp"

namespace gp::run {

Progress::Progress(std::string job, int rank) : job_(std::move(job)), rank_(rank), tty_(isatty(2) != 0), last_(clock::now()) {}

Progress::~Progress() {
  if (tty_ && printed_) std::fprintf(stderr, "\n");
}

void Progress::update(std::int64_t step, double phi, double p_over_eeff, double rate, double dt, double next_target) {
  const auto now = clock::now();
  const double secs = std::chrono::duration<double>(now - last_).count();
  if (last_step_ >= 0 && secs < (tty_ ? tty_every : log_every)) return;
  const double sps = last_step_ >= 0 && secs > 0 ? double(step - last_step_) / secs : 0.0;
  // ETA: phi ~ exp(3 eps) locally, so the target needs ln(target/phi)/3 more strain.
  std::string eta = "-";
  if (std::isfinite(next_target) && sps > 0 && rate > 0 && phi > 0) {
    const double steps = std::max(0.0, std::log(next_target / phi) / 3.0) / (rate * dt);
    char b[32];
    std::snprintf(b, sizeof b, "%.0f s", steps / sps);
    eta = b;
  }
  char line[256];
  std::snprintf(line, sizeof line, "[%s r%d] step %lld phi %.4f P/E_eff %.3e rate %.1e steps/s %.0f ETA(phi %.3g) %s",
                job_.c_str(), rank_, static_cast<long long>(step), phi, p_over_eeff, rate, sps, next_target, eta.c_str());
  if (tty_) {
    std::fprintf(stderr, "\r%s\033[K", line);
    std::fflush(stderr);
    printed_ = true;
  } else if (last_step_ >= 0) {
    logger()->info("{}", line);
  }
  last_ = now;
  last_step_ = step;
}

void Progress::finish(const std::string& what) {
  if (tty_ && printed_) {
    std::fprintf(stderr, "\n");
    printed_ = false;
  }
  logger()->info("[{} r{}] {}", job_, rank_, what);
}

}  // namespace gp::run
