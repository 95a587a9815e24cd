// The absolute-deadline timing shared by the timer and gpio-out triggers.
#pragma once

#include <atomic>
#include <cstdint>

#include "clock/clock.hpp"
#include "gpio/stoppable_sleep.hpp"
#include "gpio/tick_schedule.hpp"
#include "gpio/trigger.hpp"

namespace omega {

struct PeriodicTiming {
  MonoNs period_ns = 0;        ///< required, > 0
  MonoNs first_tick_ns = 0;    ///< absolute time of tick 0; 0: one period after the first wait()
  MonoNs max_lateness_ns = 0;  ///< a deadline already passed by more than this at wait() is missed
  MonoNs stop_poll_ns = kDefaultStopPollNs;
  /// Each tick is put off by a pseudo-random time in [0, dither_ns), the
  /// same for each tick index in every run. FIFO acquisition strobes with a
  /// dither of one sample period: a strobe exactly periodic lands at the
  /// same phase of a chip's clock strobe after strobe, and tags at one phase
  /// leave the clock unfitted. Must be below the period; 0: exactly periodic.
  MonoNs dither_ns = 0;
};

/// Throws std::invalid_argument naming the bad field and the fix.
void validate(const PeriodicTiming& timing);

class PeriodicTicker {
 public:
  PeriodicTicker(Clock& clock, const PeriodicTiming& timing);

  /// Sleeps until the next deadline. On kTick: tick.index and tick.missed are
  /// set and tick.t_ns is the clock on waking (the deadline itself on a ManualClock).
  WaitResult wait(Tick& tick, MonoNs timeout_ns) noexcept;
  /// Counts a tick that was reached but could not be delivered (a failed strobe):
  /// the next delivered tick reports it as missed.
  void add_missed(std::uint64_t n) noexcept { pending_missed_ += n; }
  void stop() noexcept { stop_.store(true, std::memory_order_release); }
  [[nodiscard]] bool stopped() const noexcept { return stop_.load(std::memory_order_acquire); }
  [[nodiscard]] Clock& clock() const noexcept { return clock_; }
  [[nodiscard]] MonoNs period() const noexcept { return schedule_.period(); }
  /// How far tick `index` is put off its place in the schedule.
  [[nodiscard]] MonoNs dither_for(std::uint64_t index) const noexcept;

 private:
  Clock& clock_;
  TickSchedule schedule_;
  MonoNs first_tick_;
  MonoNs stop_poll_;
  MonoNs dither_;
  std::atomic<bool> stop_{false};
  std::uint64_t pending_missed_ = 0;
};

}  // namespace omega
