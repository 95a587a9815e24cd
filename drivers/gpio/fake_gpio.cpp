#include "gpio/fake_gpio.hpp"

#include <stdexcept>

namespace omega {

bool FakeGpioOutputLine::set(bool high) noexcept {
  if (failures_left_ > 0) {
    --failures_left_;
    return false;
  }
  if (high == level_) return true;
  level_ = high;
  ++changes_;
  for (const Listener& listener : listeners_) listener(high);
  return true;
}

void FakeGpioEdgeInput::schedule_edge(MonoNs t_ns, bool rising) {
  if (!edges_.empty() && t_ns < edges_.back().t_ns) {
    throw std::invalid_argument("fake edges must be scheduled in time order");
  }
  const bool wanted = requested_ == GpioEdge::kBoth || (requested_ == GpioEdge::kRising) == rising;
  if (wanted) edges_.push_back({t_ns, rising});
}

void FakeGpioEdgeInput::schedule_edges(MonoNs first_ns, MonoNs period_ns, std::size_t count,
                                       bool rising) {
  for (std::size_t i = 0; i < count; ++i) {
    schedule_edge(first_ns + static_cast<MonoNs>(i) * period_ns, rising);
  }
}

// Nobody read while the edges up to `now` arrived: the queue kept the first
// `capacity_` of them and dropped the rest.
void FakeGpioEdgeInput::drop_overflow(MonoNs now) noexcept {
  std::size_t arrived = 0;
  while (arrived < edges_.size() && edges_[arrived].t_ns <= now) ++arrived;
  if (arrived <= capacity_) return;
  const auto first = edges_.begin() + static_cast<std::ptrdiff_t>(capacity_);
  const auto last = edges_.begin() + static_cast<std::ptrdiff_t>(arrived);
  dropped_ += arrived - capacity_;
  edges_.erase(first, last);
}

GpioWaitResult FakeGpioEdgeInput::wait(GpioEdgeEvent& out, MonoNs timeout_ns) noexcept {
  if (interrupted_.load(std::memory_order_acquire)) return GpioWaitResult::kInterrupted;
  if (fail_next_) {
    fail_next_ = false;
    return GpioWaitResult::kError;
  }
  const MonoNs now = clock_.now();
  drop_overflow(now);
  const MonoNs limit = now + (timeout_ns > 0 ? timeout_ns : 0);
  if (!edges_.empty() && edges_.front().t_ns <= limit) {
    clock_.sleep_until(edges_.front().t_ns);
    out = edges_.front();
    edges_.pop_front();
    return GpioWaitResult::kEdge;
  }
  clock_.sleep_until(limit);
  return GpioWaitResult::kTimeout;
}

}  // namespace omega
