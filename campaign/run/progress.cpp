#include "campaign/run/progress.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "campaign/run/log.hpp"

namespace gp::run {

namespace {
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
}

std::string human_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "-";
  char b[32];
  if (s < 120) std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 7200) std::snprintf(b, sizeof b, "%.0f min", s / 60);
  else if (s < 172800) std::snprintf(b, sizeof b, "%.1f h", s / 3600);
  else std::snprintf(b, sizeof b, "%.1f d", s / 86400);
  return b;
}

double seconds_to_phi(double target, double phi, double rate, double dt, double sps) {
  if (!std::isfinite(target) || !(sps > 0) || !(rate > 0) || !(phi > 0) || !(dt > 0)) return nan;
  const double steps = std::max(0.0, std::log(target / phi) / 3.0) / (rate * dt);
  return steps / sps;
}

double seconds_to_stop(const campaign::StopSpec& stop, double phi, double p, double strain, double rate, double dt,
                       double sps, double p_per_s) {
  double best = nan;
  const auto take = [&best](double t) {
    if (std::isfinite(t) && !(best <= t)) best = t;
  };
  if (stop.has_phi()) take(seconds_to_phi(stop.phi, phi, rate, dt, sps));
  if (stop.has_volumetric_strain() && sps > 0 && rate > 0 && dt > 0)
    take(std::max(0.0, stop.volumetric_strain / 3.0 - strain) / (rate * dt) / sps);
  if (stop.has_pressure() && p_per_s > 0) take(std::max(0.0, stop.pressure - p) / p_per_s);
  return best;
}

Progress::Progress(std::string job, int rank)
    : job_(std::move(job)), rank_(rank), tty_(isatty(2) != 0), last_(clock::now()) {}

Progress::~Progress() {
  if (tty_ && printed_) std::fprintf(stderr, "\n");
}

void Progress::update(std::int64_t step, double phi, double p_over_eeff, double rate, double dt, double next_target,
                      double strain, const campaign::StopSpec& stop) {
  const auto now = clock::now();
  const double secs = std::chrono::duration<double>(now - last_).count();
  if (last_step_ >= 0 && secs < (tty_ ? tty_every : log_every)) return;
  const bool measured = last_step_ >= 0 && secs > 0;
  const double sps = measured ? double(step - last_step_) / secs : 0.0;
  const double p_per_s = measured ? (p_over_eeff - last_p_) / secs : nan;
  const std::string to_target = human_duration(seconds_to_phi(next_target, phi, rate, dt, sps));
  const std::string to_stop = human_duration(seconds_to_stop(stop, phi, p_over_eeff, strain, rate, dt, sps, p_per_s));
  char target[64] = "";  // none once the last target is passed
  if (std::isfinite(next_target))
    std::snprintf(target, sizeof target, " ETA(phi %.3g) %s%s", next_target, to_target == "-" ? "" : "~",
                  to_target.c_str());
  char line[320];
  std::snprintf(line, sizeof line, "[%s r%d] step %lld phi %.4f P/E_eff %.3e rate %.1e steps/s %.0f%s ETA(stop) %s%s",
                job_.c_str(), rank_, static_cast<long long>(step), phi, p_over_eeff, rate, sps, target,
                to_stop == "-" ? "" : "~", to_stop.c_str());
  if (tty_) {
    // spaces over what is left of a longer previous line
    const std::size_t n = std::strlen(line);
    std::fprintf(stderr, "\r%s%*s", line, int(width_ > n ? width_ - n : 0), "");
    std::fflush(stderr);
    width_ = n;
    printed_ = true;
  } else if (last_step_ >= 0) {
    logger()->info("{}", line);
  }
  last_ = now;
  last_step_ = step;
  last_p_ = p_over_eeff;
}

void Progress::finish(const std::string& what) {
  if (tty_ && printed_) {
    std::fprintf(stderr, "\n");
    printed_ = false;
    width_ = 0;
  }
  logger()->info("[{} r{}] {}", job_, rank_, what);
}

void CampaignEta::finished(bool done, double wall_seconds, std::int64_t particle_steps) {
  if (!done || particle_steps <= 0 || !(wall_seconds > 0)) return;
  measured_ps_ += double(particle_steps);
  measured_wall_ += wall_seconds;
  ++measured_jobs_;
}

std::string CampaignEta::remaining(const std::map<std::string, store::JobStatus>& st,
                                   const std::set<std::string>& attempted) const {
  std::size_t left = 0;
  double ps = 0;
  for (const campaign::PlannedJob& j : plan_->jobs) {
    const auto it = st.find(j.id);
    const store::JobStatus s = it == st.end() ? store::JobStatus::pending : it->second;
    if (s == store::JobStatus::done || (s == store::JobStatus::failed && attempted.count(j.id))) continue;
    ++left;
    ps += j.particle_steps;
  }
  char b[320];
  if (left == 0) {
    std::snprintf(b, sizeof b, "campaign: all %zu jobs ended", plan_->jobs.size());
    return b;
  }
  const bool measured = measured_jobs_ > 0;
  const double per_s = measured ? measured_ps_ / measured_wall_ : 1e9 / plan_->cost.ns_per_particle_step;
  const std::string eta = human_duration(ps / (per_s * ranks_));
  char ranks[48] = "";
  if (ranks_ > 1) std::snprintf(ranks, sizeof ranks, " on each of %d ranks", ranks_);
  if (measured)
    std::snprintf(b, sizeof b,
                  "campaign: %zu of %zu jobs left, ~%s (estimate: %.2g planned particle-steps at %.2g per second%s, "
                  "measured over %d job(s) of this run)",
                  left, plan_->jobs.size(), eta.c_str(), ps, per_s, ranks, measured_jobs_);
  else
    std::snprintf(b, sizeof b,
                  "campaign: %zu of %zu jobs left, ~%s (estimate: %.2g planned particle-steps at %.2g per second%s, "
                  "from the plan's cost figure: %s)",
                  left, plan_->jobs.size(), eta.c_str(), ps, per_s, ranks, plan_->cost.source.c_str());
  return b;
}

}  // namespace gp::run
