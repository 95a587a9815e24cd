// An absolute-deadline sleep that a stop request from another thread can cut short.
#pragma once

#include <algorithm>
#include <atomic>

#include "clock/clock.hpp"

namespace omega {

/// How often a long sleep looks at its stop flag: the bound on how long stop()
/// takes to wake a trigger that waits on a real clock.
inline constexpr MonoNs kDefaultStopPollNs = 5'000'000;

/// Sleeps on `clock` until `deadline_ns` (absolute, through Clock::sleep_until,
/// i.e. clock_nanosleep TIMER_ABSTIME on the real clock), in slices of at most
/// `slice_ns`, checking `stop` between slices. Sleeps shorter than one slice
/// (every period of a trigger faster than 1 / slice) cost no extra wake-up, and
/// the last slice ends on the exact deadline. On a ManualClock the slices just
/// advance time. Returns false when stopped before the deadline.
inline bool sleep_until_unless_stopped(Clock& clock, MonoNs deadline_ns,
                                       const std::atomic<bool>& stop, MonoNs slice_ns) noexcept {
  for (;;) {
    if (stop.load(std::memory_order_acquire)) return false;
    const MonoNs now = clock.now();
    if (now >= deadline_ns) return true;
    clock.sleep_until(std::min(deadline_ns, now + slice_ns));
  }
}

}  // namespace omega
