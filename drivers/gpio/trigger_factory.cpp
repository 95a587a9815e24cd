#include "gpio/trigger_factory.hpp"

#include "gpio/gpio_in_trigger.hpp"
#include "gpio/gpio_out_trigger.hpp"
#include "gpio/pwm_trigger.hpp"
#include "gpio/timer_trigger.hpp"

namespace omega {

std::unique_ptr<SysfsPwm> start_or_check_pwm(const PwmSpec& spec) {
  try {
    return std::make_unique<SysfsPwm>(spec, PwmAccess::kProgram);
  } catch (const PwmError& cannot_program) {
    // A sandbox that keeps /sys read-only (the packaged unit): the channel
    // was programmed before the daemon started, and must run as asked.
    try {
      return std::make_unique<SysfsPwm>(spec, PwmAccess::kCheck);
    } catch (const PwmError& not_running) {
      throw PwmError(std::string(not_running.what()) +
                     " (programming it here failed: " + cannot_program.what() + ")");
    }
  }
}

std::unique_ptr<Trigger> make_trigger(const TriggerSpec& spec, Clock& clock) {
  const PeriodicTiming timing{.period_ns = spec.period_ns,
                              .first_tick_ns = 0,
                              .max_lateness_ns = spec.max_lateness_ns,
                              .stop_poll_ns = spec.stop_poll_ns,
                              .dither_ns = spec.dither_ns};
  switch (spec.mode) {
    case TriggerMode::kTimer: return std::make_unique<TimerTrigger>(clock, timing);
    case TriggerMode::kGpioOut: {
      const GpioOutTriggerConfig config{.timing = timing, .pulse_width_ns = spec.pulse_width_ns};
      validate(config);  // a bad rate or width is reported before the hardware is touched
      return std::make_unique<GpioOutTrigger>(open_gpio_output(spec.line, false), clock, config);
    }
    case TriggerMode::kGpioIn:
      return std::make_unique<GpioInTrigger>(
          open_gpio_edge_input(spec.line, spec.edge, spec.bias),
          GpioInTriggerConfig{.expected_period_ns = spec.period_ns,
                              .fsync_wired = spec.fsync_wired});
    case TriggerMode::kPwm: {
      auto pwm = start_or_check_pwm(spec.pwm);
      // The chips latch the rising edge: that edge's stamp is the strobe's time.
      auto edges = std::make_unique<GpioInTrigger>(
          open_gpio_edge_input(spec.line, GpioEdge::kRising, spec.bias),
          GpioInTriggerConfig{.expected_period_ns = pwm->period_ns(), .fsync_wired = true});
      return std::make_unique<PwmTrigger>(std::move(pwm), std::move(edges));
    }
  }
  return nullptr;
}

}  // namespace omega
