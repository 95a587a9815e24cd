#include "omegad/realtime.hpp"

#include <fmt/format.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace omega::service {
namespace {

void add(RealtimeOutcome& outcome, const std::string& problem) {
  if (!outcome.problems.empty()) outcome.problems += "; ";
  outcome.problems += problem;
}

}  // namespace

void lock_memory(const RealtimeConfig& config, RealtimeOutcome& outcome) {
  if (!config.lock_memory) return;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    outcome.memory_locked = true;
    return;
  }
  add(outcome, fmt::format("mlockall: {} (raise LimitMEMLOCK= or set realtime.lock_memory = false)",
                           std::strerror(errno)));
}

void make_current_thread_realtime(const RealtimeConfig& config, RealtimeOutcome& outcome) {
  if (config.sched_fifo) {
    sched_param param{};
    param.sched_priority = config.priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    if (rc == 0) {
      outcome.sched_fifo = true;
    } else {
      add(outcome, fmt::format("SCHED_FIFO priority {}: {} (needs CAP_SYS_NICE or LimitRTPRIO={} "
                               "in the unit; or set realtime.sched_fifo = false)",
                               config.priority, std::strerror(rc), config.priority));
    }
  }
  if (config.cpu >= 0) {
    if (config.cpu >= CPU_SETSIZE) {
      add(outcome, fmt::format("CPU {} is beyond CPU_SETSIZE", config.cpu));
      return;
    }
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<std::size_t>(config.cpu), &set);
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    if (rc == 0) {
      outcome.pinned = true;
    } else {
      add(outcome, fmt::format("pinning to CPU {}: {} (is there such a CPU? set realtime.cpu = -1 "
                               "for no pinning)",
                               config.cpu, std::strerror(rc)));
    }
  }
}

}  // namespace omega::service
