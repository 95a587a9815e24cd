// Time source for drivers, fakes and the sampling loop.
//
// Real code runs on CLOCK_MONOTONIC; tests run the same code on a ManualClock
// whose sleeps advance time instantly, so timing behaviour (reset delays, bus
// transfer times, sample clocks) is exercised deterministically and fast.
#pragma once

#include "omega/types.hpp"

namespace omega {

class Clock {
 public:
  virtual ~Clock() = default;
  /// Nanoseconds on this clock's monotonic time line.
  [[nodiscard]] virtual MonoNs now() const noexcept = 0;
  /// Blocks until now() >= deadline (returns at once if already past).
  virtual void sleep_until(MonoNs deadline) noexcept = 0;
  void sleep_for(MonoNs duration) noexcept { sleep_until(now() + duration); }
};

/// CLOCK_MONOTONIC with clock_nanosleep(TIMER_ABSTIME): no drift from relative sleeps.
class MonotonicClock final : public Clock {
 public:
  [[nodiscard]] MonoNs now() const noexcept override;
  void sleep_until(MonoNs deadline) noexcept override;
};

/// A clock that only moves when told to, or when someone sleeps on it.
/// Single-threaded use only (tests).
class ManualClock final : public Clock {
 public:
  explicit ManualClock(MonoNs start = 1'000'000'000) noexcept : now_(start) {}
  [[nodiscard]] MonoNs now() const noexcept override { return now_; }
  void sleep_until(MonoNs deadline) noexcept override;
  void advance(MonoNs duration) noexcept { now_ += duration; }

 private:
  MonoNs now_;
};

}  // namespace omega
