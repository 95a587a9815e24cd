#include "gpio/gpio_in_trigger.hpp"

#include <stdexcept>
#include <string>

namespace omega {

GpioInTrigger::GpioInTrigger(std::unique_ptr<GpioEdgeInput> input,
                             const GpioInTriggerConfig& config)
    : input_(std::move(input)),
      expected_period_(config.expected_period_ns),
      fsync_wired_(config.fsync_wired) {
  if (!input_) throw std::invalid_argument("gpio-in trigger needs an edge input");
  if (expected_period_ < 0) {
    throw std::invalid_argument("gpio-in expected period " + std::to_string(expected_period_) +
                                " ns must be 0 (unknown) or positive");
  }
}

void GpioInTrigger::stop() noexcept {
  stop_.store(true, std::memory_order_release);
  input_->interrupt();
}

std::uint64_t GpioInTrigger::missed_before(MonoNs t_ns) noexcept {
  std::uint64_t missed = 0;
  if (have_last_ && expected_period_ > 0 && t_ns > last_edge_ns_) {
    const MonoNs periods = (t_ns - last_edge_ns_ + expected_period_ / 2) / expected_period_;
    if (periods > 1) missed = static_cast<std::uint64_t>(periods - 1);
  }
  have_last_ = true;
  last_edge_ns_ = t_ns;
  return missed;
}

WaitResult GpioInTrigger::wait(Tick& tick, MonoNs timeout_ns) noexcept {
  if (stop_.load(std::memory_order_acquire)) return WaitResult::kStopped;
  GpioEdgeEvent edge;
  switch (input_->wait(edge, timeout_ns)) {
    case GpioWaitResult::kEdge: break;
    case GpioWaitResult::kTimeout: return WaitResult::kTimeout;
    case GpioWaitResult::kInterrupted: return WaitResult::kStopped;
    case GpioWaitResult::kError: return WaitResult::kError;
  }
  std::uint64_t missed = missed_before(edge.t_ns);
  // Drain what queued up while nobody waited: only the newest edge is current.
  GpioEdgeEvent newer;
  while (input_->wait(newer, 0) == GpioWaitResult::kEdge) {
    missed += 1 + missed_before(newer.t_ns);
    edge = newer;
  }
  next_index_ += missed;
  tick.index = next_index_++;
  tick.t_ns = edge.t_ns;
  tick.missed = missed;
  return WaitResult::kTick;
}

}  // namespace omega
