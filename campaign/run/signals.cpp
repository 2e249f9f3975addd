#include "campaign/run/signals.hpp"

namespace gp::run {

namespace {
volatile std::sig_atomic_t flag = 0;
extern "C" void on_signal(int sig) {
  flag = 1;
  std::signal(sig, SIG_DFL);
}
}  // namespace

const volatile std::sig_atomic_t* stop_flag() { return &flag; }

void install_signal_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART needed: the loop polls the flag
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void request_stop() { flag = 1; }

}  // namespace gp::run
