// Builds the configured trigger on real GPIO lines.
#pragma once

#include <memory>

#include "clock/clock.hpp"
#include "gpio/gpio_line.hpp"
#include "gpio/stoppable_sleep.hpp"
#include "gpio/sysfs_pwm.hpp"
#include "gpio/trigger.hpp"

namespace omega {

struct TriggerSpec {
  TriggerMode mode = TriggerMode::kGpioOut;
  /// gpio-out and timer: the tick period (required). gpio-in: the expected
  /// time between edges, used only to infer lost edges (0: unknown).
  MonoNs period_ns = 0;
  MonoNs pulse_width_ns = 0;   ///< gpio-out (required): see GpioOutTriggerConfig
  MonoNs max_lateness_ns = 0;  ///< gpio-out and timer: see PeriodicTiming
  MonoNs stop_poll_ns = kDefaultStopPollNs;
  MonoNs dither_ns = 0;               ///< gpio-out and timer: see PeriodicTiming
  GpioLineSpec line;                  ///< gpio-out, gpio-in and pwm (its looped-back edges)
  GpioEdge edge = GpioEdge::kRising;  ///< gpio-in
  GpioBias bias = GpioBias::kAsIs;    ///< gpio-in
  bool fsync_wired = true;            ///< gpio-in: see GpioInTriggerConfig
  PwmSpec pwm;                        ///< pwm: the channel, its period and high time
};

/// Opens the line through the configured backend. Throws GpioLineError
/// (gpio_errors.hpp) for a missing, inaccessible or busy chip or line,
/// PwmError for a PWM that cannot be programmed and does not already run as
/// asked, and std::invalid_argument for bad timing.
std::unique_ptr<Trigger> make_trigger(const TriggerSpec& spec, Clock& clock);

/// The PWM programmed here, or, where /sys is read-only to this process,
/// checked to run as `spec` asks. Throws PwmError naming the fix.
std::unique_ptr<SysfsPwm> start_or_check_pwm(const PwmSpec& spec);

}  // namespace omega
