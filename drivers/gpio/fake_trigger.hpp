// A trigger for tests: deterministic ticks on a Clock (normally a ManualClock)
// with knobs for the ways a real trigger goes wrong.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "clock/clock.hpp"
#include "gpio/trigger.hpp"

namespace omega {

struct FakeTriggerConfig {
  MonoNs period_ns = 1'000'000;
  MonoNs first_tick_ns = 0;  ///< absolute time of tick 0; 0: one period after construction
  /// Each tick is displaced by a pseudo-random offset in [-jitter, +jitter],
  /// a fixed function of (seed, index); must stay below period / 2.
  MonoNs jitter_ns = 0;
  std::uint64_t seed = 1;
  bool hardware_synchronous = true;
  TriggerMode mode = TriggerMode::kGpioOut;
};

/// Tick k is due at first + k * period + jitter(k). wait() sleeps on the clock
/// to the next tick that is due, not dropped and not inside a stall. A tick
/// whose time has already passed when wait() is called is missed, as with the
/// real periodic triggers; every tick skipped for any reason is reported in
/// the next delivered tick's `missed`. Meant for a ManualClock: it sleeps on
/// the clock in one piece, so on a real clock stop() from another thread takes
/// effect at the next wait() rather than waking the current one.
class FakeTrigger final : public Trigger {
 public:
  using TickHook = std::function<void(const Tick&)>;

  FakeTrigger(Clock& clock, const FakeTriggerConfig& config);

  /// Ticks first_index .. first_index + count - 1 never arrive.
  void drop_ticks(std::uint64_t first_index, std::uint64_t count);
  /// The trigger produces nothing in [from_ns, from_ns + duration_ns): waits
  /// time out and the ticks due inside are missed.
  void stall(MonoNs from_ns, MonoNs duration_ns);
  /// stop() is called by the trigger itself once this many ticks were delivered.
  void stop_after(std::uint64_t delivered_ticks) noexcept { stop_after_ = delivered_ticks; }
  /// Called with each tick just before wait() returns it (at the tick time).
  void on_tick(TickHook hook) { hook_ = std::move(hook); }

  WaitResult wait(Tick& tick, MonoNs timeout_ns) noexcept override;
  void stop() noexcept override { stop_.store(true, std::memory_order_release); }
  [[nodiscard]] bool hardware_synchronous() const noexcept override { return hw_sync_; }
  [[nodiscard]] TriggerMode mode() const noexcept override { return mode_; }

  /// The time tick `index` is due, jitter included.
  [[nodiscard]] MonoNs due(std::uint64_t index) const noexcept;
  [[nodiscard]] std::uint64_t delivered() const noexcept { return delivered_; }

 private:
  [[nodiscard]] bool deliverable(std::uint64_t index, MonoNs now) const noexcept;

  struct Range {
    std::uint64_t first;
    std::uint64_t count;
  };
  struct Window {
    MonoNs from;
    MonoNs to;
  };

  Clock& clock_;
  MonoNs period_;
  MonoNs first_;
  MonoNs jitter_;
  std::uint64_t seed_;
  bool hw_sync_;
  TriggerMode mode_;
  std::vector<Range> dropped_;
  std::vector<Window> stalls_;
  TickHook hook_;
  std::atomic<bool> stop_{false};
  std::uint64_t stop_after_ = 0;
  std::uint64_t next_index_ = 0;
  std::uint64_t delivered_ = 0;
};

}  // namespace omega
