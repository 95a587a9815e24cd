// Mode "pwm": the Pi's hardware PWM strobes both FSYNC pins, and its output,
// looped back to an input line, gives each rising edge with the kernel's
// timestamp (a gpio-in trigger). The strobe's period is the PWM clock's, not
// the scheduler's: no tick is late, so none is flagged irregular for it.
#pragma once

#include <memory>

#include "gpio/sysfs_pwm.hpp"
#include "gpio/trigger.hpp"

namespace omega {

class PwmTrigger final : public TriggerDecorator {
 public:
  /// `edges`: the gpio-in trigger on the looped-back line.
  PwmTrigger(std::unique_ptr<SysfsPwm> pwm, std::unique_ptr<Trigger> edges)
      : TriggerDecorator(std::move(edges)), pwm_(std::move(pwm)) {}

  WaitResult wait(Tick& tick, MonoNs timeout_ns) noexcept override {
    return inner().wait(tick, timeout_ns);
  }
  [[nodiscard]] TriggerMode mode() const noexcept override { return TriggerMode::kPwm; }
  [[nodiscard]] const SysfsPwm& pwm() const noexcept { return *pwm_; }

 private:
  // Destroyed before the input line (the base's): the strobe stops first.
  std::unique_ptr<SysfsPwm> pwm_;
};

/// Mode "pwm" on the simulated rig: the edges of a simulated PWM
/// (FakePwmEdgeInput, through a gpio-in trigger), with no sysfs PWM to own.
class SimulatedPwmTrigger final : public TriggerDecorator {
 public:
  explicit SimulatedPwmTrigger(std::unique_ptr<Trigger> edges)
      : TriggerDecorator(std::move(edges)) {}

  WaitResult wait(Tick& tick, MonoNs timeout_ns) noexcept override {
    return inner().wait(tick, timeout_ns);
  }
  [[nodiscard]] TriggerMode mode() const noexcept override { return TriggerMode::kPwm; }
};

}  // namespace omega
