// Mode "gpio-in": ticks are edges on an input line, stamped by the kernel.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "gpio/gpio_line.hpp"
#include "gpio/trigger.hpp"

namespace omega {

struct GpioInTriggerConfig {
  /// Nominal time between delivered edges (for "both" edges: between a rising
  /// and the next falling one). 0: unknown, lost edges are not inferred.
  MonoNs expected_period_ns = 0;
  /// The same signal reaches both chips' FSYNC pins (an external timer or a
  /// looped-back PWM wired to both). False for one chip's INT line.
  bool fsync_wired = true;
};

/// Edges come with the kernel's CLOCK_MONOTONIC timestamp, taken in the IRQ
/// handler, so the tick time does not include our wake-up latency. Edges that
/// queued up while the caller was busy are not delivered as a burst: the newest
/// becomes the tick and the older ones count as missed. Lost edges (the v1
/// kernel queue drops new events when its 16 slots are full) are inferred from
/// the gap between stamps when expected_period_ns is set: a gap of n periods
/// (rounded) means n - 1 edges were lost.
class GpioInTrigger final : public Trigger {
 public:
  GpioInTrigger(std::unique_ptr<GpioEdgeInput> input, const GpioInTriggerConfig& config);

  WaitResult wait(Tick& tick, MonoNs timeout_ns) noexcept override;
  void stop() noexcept override;
  [[nodiscard]] bool hardware_synchronous() const noexcept override { return fsync_wired_; }
  [[nodiscard]] TriggerMode mode() const noexcept override { return TriggerMode::kGpioIn; }

  [[nodiscard]] const GpioEdgeInput& input() const noexcept { return *input_; }

 private:
  /// Lost edges implied by the gap from the previous edge seen to this one.
  std::uint64_t missed_before(MonoNs t_ns) noexcept;

  std::unique_ptr<GpioEdgeInput> input_;
  MonoNs expected_period_;
  bool fsync_wired_;
  std::atomic<bool> stop_{false};
  bool have_last_ = false;
  MonoNs last_edge_ns_ = 0;
  std::uint64_t next_index_ = 0;
};

}  // namespace omega
