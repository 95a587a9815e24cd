#include "gpio/fake_gpio.hpp"

#include <algorithm>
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

FakePwmEdgeInput::FakePwmEdgeInput(Clock& clock, const PwmWaveform& wave,
                                   MonoNs max_stamp_latency_ns, std::uint64_t seed,
                                   std::size_t queue_capacity)
    : clock_(clock),
      wave_(wave),
      max_latency_ns_(std::max<MonoNs>(0, max_stamp_latency_ns)),
      seed_(seed),
      capacity_(queue_capacity) {
  if (wave.period_ns <= 0 || wave.high_ns <= 0 || wave.high_ns >= wave.period_ns) {
    throw std::invalid_argument("a PWM waveform needs 0 < high < period");
  }
}

namespace {
constexpr MonoNs kInterruptSliceNs = 20'000'000;
}  // namespace

MonoNs FakePwmEdgeInput::stamp(std::int64_t k) const noexcept {
  if (max_latency_ns_ == 0) return wave_.rise(k);
  // splitmix64 of the edge's index: the same edge always gets the same
  // stamp, whoever asks and when.
  std::uint64_t z = seed_ + 0x9E3779B97F4A7C15ull * static_cast<std::uint64_t>(k + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return wave_.rise(k) + static_cast<MonoNs>(z % static_cast<std::uint64_t>(max_latency_ns_));
}

void FakePwmEdgeInput::arrive(MonoNs now) noexcept {
  // Edges are stamped in order: the latency is below one period.
  for (; stamp(next_edge_) <= now; ++next_edge_) {
    if (queued_.size() < capacity_) {
      queued_.push_back({stamp(next_edge_), true});
    } else {
      ++dropped_;
    }
  }
}

GpioWaitResult FakePwmEdgeInput::wait(GpioEdgeEvent& out, MonoNs timeout_ns) noexcept {
  if (interrupted_.load(std::memory_order_acquire)) return GpioWaitResult::kInterrupted;
  const MonoNs now = clock_.now();
  arrive(now);
  if (queued_.empty()) {
    const MonoNs next = stamp(next_edge_);
    const MonoNs limit = now + std::max<MonoNs>(0, timeout_ns);
    const MonoNs until = std::min(next, limit);
    // In slices, so that interrupt() ends a long wait soon, as it does the
    // kernel's.
    for (MonoNs t = clock_.now(); t < until; t = clock_.now()) {
      if (interrupted_.load(std::memory_order_acquire)) return GpioWaitResult::kInterrupted;
      clock_.sleep_until(std::min(until, t + kInterruptSliceNs));
    }
    if (next > limit) return GpioWaitResult::kTimeout;
    arrive(clock_.now());
  }
  if (interrupted_.load(std::memory_order_acquire)) return GpioWaitResult::kInterrupted;
  out = queued_.front();
  queued_.pop_front();
  return GpioWaitResult::kEdge;
}

}  // namespace omega
