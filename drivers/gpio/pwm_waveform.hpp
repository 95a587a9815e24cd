// A hardware PWM's output as a function of time: rising every period_ns from
// first_rise_ns, high for high_ns. The simulated rig drives the fake chips'
// FSYNC pins and the fake looped-back input line from one of these, so both
// see the same edges at the same instants, with no thread in between (as the
// Pi's PWM block runs on its own clock, PWM_CTL/RNG/DAT, BCM2835 ARM
// Peripherals 9.4).
#pragma once

#include <cstdint>

#include "clock/clock.hpp"

namespace omega {

struct PwmWaveform {
  MonoNs first_rise_ns = 0;
  MonoNs period_ns = 0;  ///< > 0
  MonoNs high_ns = 0;    ///< 0 < high_ns < period_ns

  /// The k-th rising edge (k >= 0).
  [[nodiscard]] MonoNs rise(std::int64_t k) const noexcept { return first_rise_ns + k * period_ns; }
  /// Rising edges at or before t.
  [[nodiscard]] std::int64_t rises_through(MonoNs t) const noexcept {
    return t < first_rise_ns ? 0 : (t - first_rise_ns) / period_ns + 1;
  }
  [[nodiscard]] bool level_at(MonoNs t) const noexcept {
    return t >= first_rise_ns && (t - first_rise_ns) % period_ns < high_ns;
  }
  /// A rising edge in (after, until].
  [[nodiscard]] bool rises_in(MonoNs after, MonoNs until) const noexcept {
    return rises_through(until) > rises_through(after);
  }
};

}  // namespace omega
