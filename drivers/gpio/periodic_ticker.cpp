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
  if (timing.dither_ns < 0 || timing.dither_ns >= timing.period_ns) {
    throw std::invalid_argument("trigger dither " + std::to_string(timing.dither_ns) +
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
      stop_poll_(timing.stop_poll_ns),
      dither_(timing.dither_ns) {
  validate(timing);
}

MonoNs PeriodicTicker::dither_for(std::uint64_t index) const noexcept {
  // splitmix64 of the index: uniform, the same for every run, and without
  // the lattice a quasi-random sequence (multiples of the golden ratio) has.
  // A clock fit can tilt through a lattice's aligned gaps: 40 us of bias.
  std::uint64_t z = index + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  const double unit = static_cast<double>(z >> 11) * 0x1.0p-53;
  return static_cast<MonoNs>(unit * static_cast<double>(dither_));
}

WaitResult PeriodicTicker::wait(Tick& tick, MonoNs timeout_ns) noexcept {
  if (stopped()) return WaitResult::kStopped;
  const MonoNs now = clock_.now();
  if (!schedule_.started())
    schedule_.start(first_tick_ != 0 ? first_tick_ : now + schedule_.period());
  // A dithered tick is due up to dither_ after its deadline in the schedule:
  // it is not missed before then.
  pending_missed_ += schedule_.skip_missed(now - dither_);

  MonoNs deadline = schedule_.next_deadline();
  if (dither_ > 0) deadline += dither_for(schedule_.next_index());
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
