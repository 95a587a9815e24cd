// Mode "gpio-out": we strobe both chips' FSYNC pins from one output line.
#pragma once

#include <cstdint>
#include <memory>

#include "gpio/gpio_line.hpp"
#include "gpio/periodic_ticker.hpp"
#include "gpio/trigger.hpp"

namespace omega {

struct GpioOutTriggerConfig {
  PeriodicTiming timing;
  /// How long the strobe stays high, 0 < width < period. The chip latches the
  /// rising edge, but the latch is re-armed from the pin level at each internal
  /// sample, so the tag is on every sample taken while the pin is high and on
  /// the first one after it falls. Holding the strobe until the first read
  /// starts (plan_sync_timing()'s strobe_width_ns) puts the tag on both chips'
  /// read samples whatever their phase; a few microseconds tags only the first
  /// sample after the edge, which a read one sample period later may miss.
  MonoNs pulse_width_ns = 0;
};

/// Throws std::invalid_argument for a bad period or pulse width, naming the fix.
void validate(const GpioOutTriggerConfig& config);

/// Each tick: at the deadline, drive the line high, hold it pulse_width_ns,
/// drive it low, then return. The tick time is the strobe instant (the middle
/// of the set-high call); wait() returns pulse_width_ns after it.
class GpioOutTrigger final : public Trigger {
 public:
  /// Throws std::invalid_argument for a bad period or pulse width.
  GpioOutTrigger(std::unique_ptr<GpioOutputLine> line, Clock& clock,
                 const GpioOutTriggerConfig& config);
  ~GpioOutTrigger() override;
  GpioOutTrigger(const GpioOutTrigger&) = delete;
  GpioOutTrigger& operator=(const GpioOutTrigger&) = delete;

  WaitResult wait(Tick& tick, MonoNs timeout_ns) noexcept override;
  void stop() noexcept override { ticker_.stop(); }
  [[nodiscard]] bool hardware_synchronous() const noexcept override { return true; }
  [[nodiscard]] TriggerMode mode() const noexcept override { return TriggerMode::kGpioOut; }

  /// Set-high or set-low calls the kernel refused (each made wait() return kError).
  [[nodiscard]] std::uint64_t strobe_failures() const noexcept { return strobe_failures_; }
  [[nodiscard]] const GpioOutputLine& line() const noexcept { return *line_; }

 private:
  std::unique_ptr<GpioOutputLine> line_;
  PeriodicTicker ticker_;
  MonoNs pulse_width_;
  std::uint64_t strobe_failures_ = 0;
};

}  // namespace omega
