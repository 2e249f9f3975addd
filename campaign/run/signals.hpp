#pragma once
// SIGINT / SIGTERM during `grainpress run`: the first one sets a flag (the
// running compaction finishes its step, writes a checkpoint and reports
// "interrupted"; no new job starts); the handler then reverts to the default,
// so a second signal ends the process at once.
#include <csignal>

namespace gp::run {

// The flag; 0 until a signal arrives.
const volatile std::sig_atomic_t* stop_flag();
void install_signal_handlers();
void request_stop();  // as if a signal had arrived (MPI: rank 0 tells workers)

}  // namespace gp::run
