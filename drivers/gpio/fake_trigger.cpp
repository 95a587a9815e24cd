#include "gpio/fake_trigger.hpp"

#include <algorithm>
#include <stdexcept>

namespace omega {
namespace {

// SplitMix64: a fixed, well-mixed function of (seed, index), so a tick's
// jitter does not depend on how often wait() was called.
std::uint64_t mix(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace

FakeTrigger::FakeTrigger(Clock& clock, const FakeTriggerConfig& config)
    : clock_(clock),
      period_(config.period_ns),
      first_(config.first_tick_ns != 0 ? config.first_tick_ns : clock.now() + config.period_ns),
      jitter_(config.jitter_ns),
      seed_(config.seed),
      hw_sync_(config.hardware_synchronous),
      mode_(config.mode) {
  if (period_ <= 0) throw std::invalid_argument("fake trigger period must be positive");
  if (jitter_ < 0 || 2 * jitter_ >= period_) {
    throw std::invalid_argument("fake trigger jitter must be in [0, period / 2)");
  }
}

void FakeTrigger::drop_ticks(std::uint64_t first_index, std::uint64_t count) {
  dropped_.push_back({first_index, count});
}

void FakeTrigger::stall(MonoNs from_ns, MonoNs duration_ns) {
  stalls_.push_back({from_ns, from_ns + duration_ns});
}

MonoNs FakeTrigger::due(std::uint64_t index) const noexcept {
  MonoNs t = first_ + static_cast<MonoNs>(index) * period_;
  if (jitter_ > 0) {
    const auto span = static_cast<std::uint64_t>(2 * jitter_ + 1);
    t += static_cast<MonoNs>(mix(seed_ ^ mix(index)) % span) - jitter_;
  }
  return t;
}

bool FakeTrigger::deliverable(std::uint64_t index, MonoNs now) const noexcept {
  const MonoNs t = due(index);
  if (t < now) return false;
  for (const Range& r : dropped_) {
    if (index >= r.first && index - r.first < r.count) return false;
  }
  for (const Window& w : stalls_) {
    if (t >= w.from && t < w.to) return false;
  }
  return true;
}

WaitResult FakeTrigger::wait(Tick& tick, MonoNs timeout_ns) noexcept {
  if (stop_.load(std::memory_order_acquire)) return WaitResult::kStopped;
  const MonoNs now = clock_.now();
  const MonoNs limit = now + std::max<MonoNs>(0, timeout_ns);
  std::uint64_t index = next_index_;
  while (!deliverable(index, now) && due(index) <= limit) ++index;
  if (due(index) > limit) {
    clock_.sleep_until(limit);
    return WaitResult::kTimeout;
  }
  clock_.sleep_until(due(index));
  tick.index = index;
  tick.t_ns = due(index);
  tick.missed = index - next_index_;
  next_index_ = index + 1;
  ++delivered_;
  if (hook_) hook_(tick);
  if (stop_after_ != 0 && delivered_ >= stop_after_) stop();
  return WaitResult::kTick;
}

}  // namespace omega
