#pragma once
// Progress of a running compaction, and the campaign's remaining time.
//
// Progress: on a terminal (stderr is a tty) one live line, rewritten in
// place (a carriage return and spaces over the rest of the last line: no
// escape sequences, so nothing to switch off for NO_COLOR); off a
// terminal, a line on the spdlog logger "campaign" every `log_every` wall
// seconds. The line: job, step, phi, P/E_eff, strain rate, steps/s, and two
// estimates, marked "~": the time to the next phi target and the time to
// the job's stop condition. Both assume the current strain rate and the
// steps/s measured since the last line: a phi (target or stop) needs
// ln(phi_t/phi)/3 more per-edge strain (phi ~ exp(3 eps) locally; an
// underestimate once the packing saturates), a volumetric strain stop
// needs (stop - 3 eps)/3; a pressure stop is extrapolated linearly from the
// change of P/E_eff since the last line (an overestimate, as P grows
// faster than linearly). Of several stop conditions, the first met counts.
// A schedule whose rate changes later (rate steps, until_phi) makes the
// estimate wrong by that change.
//
// CampaignEta: the runner's remaining-time estimate, logged at every job
// start and finish: the planned particle-steps (campaign/plan) of every job
// not yet done, over the speed measured in this run (particle-steps /
// wall seconds summed over the jobs that finished, times the ranks running
// jobs at once); before any has finished, the plan's cost figure. Running
// jobs count whole; failed ones drop out.
#include <chrono>
#include <cstdint>
#include <map>
#include <set>
#include <string>

#include "campaign/plan/plan.hpp"
#include "campaign/spec/campaign_spec.hpp"

namespace gp::run {

// "45 s", "12 min", "3.2 h", "-" if not finite or negative.
std::string human_duration(double seconds);

// Estimated seconds to the job's stop (see the top of the file), NaN if
// none can be made. `strain` per-edge true strain, `rate` its rate per tau,
// `p_per_s` the rate of change of P/E_eff per wall second (NaN if unknown).
double seconds_to_stop(const campaign::StopSpec& stop, double phi, double p_over_eeff, double strain, double rate,
                       double dt, double steps_per_s, double p_per_s);
// Estimated seconds until phi reaches `target`, NaN if none can be made.
double seconds_to_phi(double target, double phi, double rate, double dt, double steps_per_s);

class Progress {
 public:
  Progress(std::string job, int rank);
  ~Progress();
  // `next_target` NaN if none left; `rate` per-edge 1/tau; dt tau; `strain`
  // the per-edge true strain; `stop` the protocol's stop condition.
  void update(std::int64_t step, double phi, double p_over_eeff, double rate, double dt, double next_target,
              double strain, const campaign::StopSpec& stop);
  void finish(const std::string& what);
  static constexpr double log_every = 10.0;  // s, off a terminal
  static constexpr double tty_every = 0.5;   // s, on a terminal

 private:
  using clock = std::chrono::steady_clock;
  std::string job_;
  int rank_;
  bool tty_;
  bool printed_ = false;
  std::size_t width_ = 0;  // of the live line last printed
  clock::time_point last_;
  std::int64_t last_step_ = -1;
  double last_p_ = 0;
};

class CampaignEta {
 public:
  // `ranks` jobs run at once (MPI workers; 1 serial).
  CampaignEta(const campaign::Plan& plan, int ranks) : plan_(&plan), ranks_(ranks < 1 ? 1 : ranks) {}
  // A job of this run ended (any status); a done one with particle-steps
  // counts towards the measured speed.
  void finished(bool done, double wall_seconds, std::int64_t particle_steps);
  // One line: "campaign: 5 of 12 jobs left, ~3.2 h (estimate: ...)". `st`
  // every job's status in the database, `attempted` the jobs started in
  // this run (a failed one is not retried again).
  std::string remaining(const std::map<std::string, store::JobStatus>& st,
                        const std::set<std::string>& attempted) const;

 private:
  const campaign::Plan* plan_;
  int ranks_;
  double measured_ps_ = 0, measured_wall_ = 0;
  int measured_jobs_ = 0;
};

}  // namespace gp::run
