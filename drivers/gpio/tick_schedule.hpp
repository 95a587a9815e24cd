// The deadlines of a periodic trigger, and what to do when one has passed.
#pragma once

#include <cstdint>

#include "omega/types.hpp"

namespace omega {

/// Deadlines first + k * period. A deadline that has already passed by more
/// than max_lateness when the trigger comes to wait for it is skipped and
/// counted as missed: the trigger never bursts to catch up, so the tick times
/// stay on the grid and a late loop loses ticks visibly instead of crowding them.
class TickSchedule {
 public:
  TickSchedule(MonoNs period_ns, MonoNs max_lateness_ns) noexcept
      : period_(period_ns), max_lateness_(max_lateness_ns) {}

  void start(MonoNs first_deadline_ns) noexcept {
    next_ = first_deadline_ns;
    started_ = true;
  }
  [[nodiscard]] bool started() const noexcept { return started_; }
  [[nodiscard]] MonoNs period() const noexcept { return period_; }
  [[nodiscard]] MonoNs next_deadline() const noexcept { return next_; }
  [[nodiscard]] std::uint64_t next_index() const noexcept { return index_; }

  /// Skips every deadline that `now_ns` is later than by more than max_lateness;
  /// returns how many were skipped (each one a missed tick).
  std::uint64_t skip_missed(MonoNs now_ns) noexcept {
    const MonoNs late = now_ns - max_lateness_ - next_;
    if (late <= 0) return 0;
    const auto skipped = static_cast<std::uint64_t>((late + period_ - 1) / period_);
    next_ += static_cast<MonoNs>(skipped) * period_;
    index_ += skipped;
    return skipped;
  }

  /// The deadline at next_index() was served.
  void advance() noexcept {
    next_ += period_;
    ++index_;
  }

 private:
  MonoNs period_;
  MonoNs max_lateness_;
  MonoNs next_ = 0;
  std::uint64_t index_ = 0;
  bool started_ = false;
};

}  // namespace omega
