#include "gpio/periodic_ticker.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace omega {

void validate(const PeriodicTiming& timing) {
  if (timing.period_ns <= 0) {
    throw std::invalid_argument("trigger period " + std::to_string(timing.period_ns) +
                                " ns must be positive: set [sampling] rate_hz to a positive rate");
  }
  if (timing.max_lateness_ns < 0 || timing.max_lateness_ns >= timing.period_ns) {
    throw std::invalid_argument("trigger max lateness " + std::to_string(timing.max_lateness_ns) +
                                " ns must be in [0, period " + std::to_string(timing.period_ns) +
                                " ns)");
  }
  if (timing.stop_poll_ns <= 0) {
    throw std::invalid_argument("trigger stop poll interval must be positive");
  }
}

PeriodicTicker::PeriodicTicker(Clock& clock, const PeriodicTiming& timing)
    : clock_(clock),
      schedule_(timing.period_ns, timing.max_lateness_ns),
      first_tick_(timing.first_tick_ns),
      stop_poll_(timing.stop_poll_ns) {
  validate(timing);
}

WaitResult PeriodicTicker::wait(Tick& tick, MonoNs timeout_ns) noexcept {
  if (stopped()) return WaitResult::kStopped;
  const MonoNs now = clock_.now();
  if (!schedule_.started())
    schedule_.start(first_tick_ != 0 ? first_tick_ : now + schedule_.period());
  pending_missed_ += schedule_.skip_missed(now);

  const MonoNs deadline = schedule_.next_deadline();
  const MonoNs limit = now + std::max<MonoNs>(0, timeout_ns);
  if (deadline > limit) {
    return sleep_until_unless_stopped(clock_, limit, stop_, stop_poll_) ? WaitResult::kTimeout
                                                                        : WaitResult::kStopped;
  }
  if (!sleep_until_unless_stopped(clock_, deadline, stop_, stop_poll_)) return WaitResult::kStopped;

  tick.index = schedule_.next_index();
  tick.missed = pending_missed_;
  tick.t_ns = clock_.now();
  pending_missed_ = 0;
  schedule_.advance();
  return WaitResult::kTick;
}

}  // namespace omega
