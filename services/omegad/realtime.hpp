// Real-time scheduling for the sampling thread, as far as the configuration
// asks and the system permits. Nothing here is fatal: what could not be done
// is returned as text, and the daemon logs it once and runs on.
#pragma once

#include <string>

#include "omegad/config.hpp"

namespace omega::service {

struct RealtimeOutcome {
  bool sched_fifo = false;     ///< the calling thread now runs SCHED_FIFO
  bool pinned = false;         ///< the calling thread is pinned to config.cpu
  bool memory_locked = false;  ///< mlockall succeeded
  std::string problems;        ///< "; "-separated, empty when everything asked for was done
};

/// Process-wide: mlockall(MCL_CURRENT | MCL_FUTURE). Call before starting threads.
void lock_memory(const RealtimeConfig& config, RealtimeOutcome& outcome);
/// For the calling thread: SCHED_FIFO at config.priority, and CPU affinity.
void make_current_thread_realtime(const RealtimeConfig& config, RealtimeOutcome& outcome);

}  // namespace omega::service
