// Builds the configured trigger on real GPIO lines.
#pragma once

#include <memory>

#include "clock/clock.hpp"
#include "gpio/gpio_line.hpp"
#include "gpio/stoppable_sleep.hpp"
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
  GpioLineSpec line;                  ///< gpio-out and gpio-in
  GpioEdge edge = GpioEdge::kRising;  ///< gpio-in
  GpioBias bias = GpioBias::kAsIs;    ///< gpio-in
  bool fsync_wired = true;            ///< gpio-in: see GpioInTriggerConfig
};

/// Opens the line through the configured backend. Throws GpioLineError
/// (gpio_errors.hpp) for a missing, inaccessible or busy chip or line, and
/// std::invalid_argument for bad timing.
std::unique_ptr<Trigger> make_trigger(const TriggerSpec& spec, Clock& clock);

}  // namespace omega
