#pragma once
// Progress of a running compaction. On a terminal (stderr is a tty) one
// live line, rewritten in place: job, step, phi, P/E_eff, strain rate,
// steps/s, ETA to the next phi target. Off a terminal, a line on the spdlog
// logger "campaign" every `log_every` wall seconds.
#include <chrono>
#include <cstdint>
#include <string>

namespace gp::run {

class Progress {
 public:
  Progress(std::string job, int rank);
  ~Progress();
  // `next_target` NaN if none left; `rate` per-edge 1/tau; dt tau.
  void update(std::int64_t step, double phi, double p_over_eeff, double rate, double dt, double next_target);
  void finish(const std::string& what);
  static constexpr double log_every = 10.0;  // s, off a terminal
  static constexpr double tty_every = 0.5;   // s, on a terminal

 private:
  using clock = std::chrono::steady_clock;
  std::string job_;
  int rank_;
  bool tty_;
  bool printed_ = false;
  clock::time_point last_;
  std::int64_t last_step_ = -1;
};

}  // namespace gp::run
