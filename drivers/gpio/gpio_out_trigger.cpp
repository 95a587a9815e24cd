#include "gpio/gpio_out_trigger.hpp"

#include <stdexcept>
#include <string>

namespace omega {

void validate(const GpioOutTriggerConfig& config) {
  validate(config.timing);
  if (config.pulse_width_ns <= 0 || config.pulse_width_ns >= config.timing.period_ns) {
    throw std::invalid_argument(
        "gpio-out pulse width " + std::to_string(config.pulse_width_ns) +
        " ns must be positive and shorter than the tick period " +
        std::to_string(config.timing.period_ns) +
        " ns: set [trigger] pulse_width_us between 1 and the period (plan_sync_timing gives the "
        "width that tags both chips' samples)");
  }
}

GpioOutTrigger::GpioOutTrigger(std::unique_ptr<GpioOutputLine> line, Clock& clock,
                               const GpioOutTriggerConfig& config)
    : line_(std::move(line)), ticker_(clock, config.timing), pulse_width_(config.pulse_width_ns) {
  validate(config);
  if (!line_) throw std::invalid_argument("gpio-out trigger needs an output line");
  line_->set(false);
}

GpioOutTrigger::~GpioOutTrigger() {
  line_->set(false);
}

WaitResult GpioOutTrigger::wait(Tick& tick, MonoNs timeout_ns) noexcept {
  const WaitResult result = ticker_.wait(tick, timeout_ns);
  if (result != WaitResult::kTick) return result;

  Clock& clock = ticker_.clock();
  const MonoNs before = clock.now();
  if (!line_->set(true)) {
    ++strobe_failures_;
    ticker_.add_missed(1);  // the chips were not strobed: this tick is lost
    return WaitResult::kError;
  }
  const MonoNs after = clock.now();
  // The edge happened inside the set call; the middle is the best estimate and
  // waiting from `after` guarantees the configured width.
  tick.t_ns = before + (after - before) / 2;
  tick.uncertainty_ns = (after - before + 1) / 2;
  clock.sleep_until(after + pulse_width_);
  if (!line_->set(false)) {
    ++strobe_failures_;
    ticker_.add_missed(1);  // a strobe stuck high tags every later sample: not a usable tick
    return WaitResult::kError;
  }
  return WaitResult::kTick;
}

}  // namespace omega
