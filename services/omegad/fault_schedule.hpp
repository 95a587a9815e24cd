// The simulated rig's scheduled faults ([[simulation.faults]]): a trigger
// wrapper that, in the sampling thread between one pair's transfers and the
// next, turns each fault on and off on the fake bus and chips at its time,
// and counts the ticks it covered, so that a test can hold the daemon's
// counters to exactly what was injected.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "clock/clock.hpp"
#include "gpio/trigger.hpp"
#include "omega/imu_source.hpp"
#include "omegad/config.hpp"

namespace omega {
class FakeI2cBus;
class FakeMpu9150;
}  // namespace omega

namespace omega::service {

/// A sensor's signal with a shock that can be switched on: 20 g added to X,
/// past every accelerometer range, so the chip's output clips as in a blow.
class ShockableSource final : public ImuSignalSource {
 public:
  explicit ShockableSource(ImuSignalSource& inner) : inner_(inner) {}
  ImuSample sample(MonoNs t) override;
  void set_shock(bool on) noexcept { shock_.store(on, std::memory_order_relaxed); }

 private:
  ImuSignalSource& inner_;
  std::atomic<bool> shock_{false};
};

enum class FaultPhase : std::uint8_t { kPending, kActive, kCleared };
/// "pending", "active", "cleared".
std::string_view to_string(FaultPhase phase) noexcept;

/// One fault's progress, readable from any thread.
struct FaultProgress {
  SimFault spec;
  FaultPhase phase = FaultPhase::kPending;
  std::uint64_t ticks = 0;  ///< ticks delivered while it was active
  MonoNs applied_ns = 0;    ///< when it was switched on (0: not yet)
  MonoNs cleared_ns = 0;    ///< when it was switched off (0: not yet)
};

/// What the faults act on: the simulated rig's parts.
struct FaultTargets {
  FakeI2cBus* bus = nullptr;
  std::array<FakeMpu9150*, 2> chips{};
  std::array<ShockableSource*, 2> sources{};
  std::array<std::uint8_t, 2> addresses{};
};

/// A "jitter" fault delays each tick before the inner trigger sees it: the
/// inner trigger, waking past its deadline, strobes at once (or, later than
/// its lateness bound, counts the tick missed), so the strobe and the tick's
/// timestamp are late together, as with a trigger that jitters.
class FaultInjectingTrigger final : public TriggerDecorator {
 public:
  /// Times in `faults` are after `start_ns`; period_ns is the inner trigger's.
  FaultInjectingTrigger(std::unique_ptr<Trigger> inner, Clock& clock, MonoNs start_ns,
                        MonoNs period_ns, const std::vector<SimFault>& faults,
                        FaultTargets targets);

  WaitResult wait(Tick& tick, MonoNs timeout_ns) noexcept override;

  [[nodiscard]] std::size_t fault_count() const noexcept { return count_; }
  /// Thread-safe: a consistent-enough snapshot for STATUS (each field atomic).
  [[nodiscard]] FaultProgress progress(std::size_t index) const noexcept;

 private:
  struct Slot {
    SimFault spec;
    MonoNs on_ns = 0;
    MonoNs off_ns = 0;
    std::atomic<FaultPhase> phase{FaultPhase::kPending};
    std::atomic<std::uint64_t> ticks{0};
    std::atomic<MonoNs> applied_ns{0};
    std::atomic<MonoNs> cleared_ns{0};
  };

  void switch_fault(const Slot& slot, bool on) noexcept;
  /// Sleeps past the inner trigger's next deadline by a pseudo-random part
  /// of jitter_ns_; false if stopped meanwhile.
  bool delay_next_tick() noexcept;

  Clock& clock_;
  MonoNs period_ns_;
  MonoNs jitter_ns_ = 0;  ///< 0: no jitter fault active
  /// The inner trigger's schedule, deadline k = schedule_origin_ns_ + k x
  /// period (the earliest tick seen, its delay taken off); 0: no tick yet.
  MonoNs schedule_origin_ns_ = 0;
  std::uint64_t next_index_ = 0;
  MonoNs delay_ns_ = 0;  ///< added before the tick being waited for
  std::uint64_t draws_ = 0;
  FaultTargets targets_;
  std::unique_ptr<Slot[]> slots_;
  std::size_t count_ = 0;
};

}  // namespace omega::service
