#include "gpio/trigger_factory.hpp"

#include "gpio/gpio_in_trigger.hpp"
#include "gpio/gpio_out_trigger.hpp"
#include "gpio/timer_trigger.hpp"

namespace omega {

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
  }
  return nullptr;
}

}  // namespace omega
