// Mode "timer": ticks from an absolute-deadline timer and nothing else.
#pragma once

#include "gpio/periodic_ticker.hpp"
#include "gpio/trigger.hpp"

namespace omega {

/// No wiring: the chips are not strobed, so pairs are not hardware-synchronous
/// (simulation, bench set-ups, a rig without the FSYNC wire).
class TimerTrigger final : public Trigger {
 public:
  TimerTrigger(Clock& clock, const PeriodicTiming& timing) : ticker_(clock, timing) {}

  WaitResult wait(Tick& tick, MonoNs timeout_ns) noexcept override {
    return ticker_.wait(tick, timeout_ns);
  }
  void stop() noexcept override { ticker_.stop(); }
  [[nodiscard]] bool hardware_synchronous() const noexcept override { return false; }
  [[nodiscard]] TriggerMode mode() const noexcept override { return TriggerMode::kTimer; }

 private:
  PeriodicTicker ticker_;
};

}  // namespace omega
