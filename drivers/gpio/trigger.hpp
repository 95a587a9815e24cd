// A Trigger hands out ticks: the instants at which both chips are sampled.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string_view>
#include <utility>

#include "omega/names.hpp"
#include "omega/types.hpp"

namespace omega {

struct Tick {
  std::uint64_t index = 0;   ///< counts every tick the trigger produced, missed ones included
  MonoNs t_ns = 0;           ///< CLOCK_MONOTONIC time of the strobe or edge
  std::uint64_t missed = 0;  ///< ticks lost since the previous one returned by wait()
  /// The edge lies within t_ns +- this, as far as the trigger knows (gpio-out:
  /// half the set call; 0 where it has no better idea than t_ns).
  MonoNs uncertainty_ns = 0;
};

enum class TriggerMode : std::uint8_t {
  kGpioOut,  ///< we drive an output line wired to both FSYNC pins
  kGpioIn,   ///< edges on an input line (external timer, PWM loop-back, a chip's INT)
  kTimer,    ///< no wiring at all: pairs are not hardware-synchronous
  kPwm,      ///< the hardware PWM strobes FSYNC; its edges come back on an input line
};
/// The modes' names ([trigger] mode, STATUS): one table, both directions.
inline constexpr std::array<NamedValue<TriggerMode>, 4> kTriggerModeNames{{
    {TriggerMode::kGpioOut, "gpio-out"},
    {TriggerMode::kGpioIn, "gpio-in"},
    {TriggerMode::kTimer, "timer"},
    {TriggerMode::kPwm, "pwm"},
}};

std::string_view to_string(TriggerMode mode) noexcept;

enum class WaitResult : std::uint8_t { kTick, kTimeout, kStopped, kError };

class Trigger {
 public:
  virtual ~Trigger() = default;
  /// Blocks until the next tick, at most timeout_ns; kStopped once stop() was called.
  virtual WaitResult wait(Tick& tick, MonoNs timeout_ns) noexcept = 0;
  /// Thread-safe; wakes a blocked wait().
  virtual void stop() noexcept = 0;
  /// True when the tick also strobed both chips' FSYNC pins (gpio-out, or gpio-in wired to FSYNC).
  [[nodiscard]] virtual bool hardware_synchronous() const noexcept = 0;
  [[nodiscard]] virtual TriggerMode mode() const noexcept = 0;
};

/// A trigger that wraps another (a simulated fault, a test's probe): the
/// wrapped one's mode and synchrony are the wrapper's, and stop() stops both.
/// The wrapper's own waits end early once stopped() is true.
class TriggerDecorator : public Trigger {
 public:
  explicit TriggerDecorator(std::unique_ptr<Trigger> inner) : inner_(std::move(inner)) {}
  void stop() noexcept override {
    stopped_.store(true, std::memory_order_release);
    inner_->stop();
  }
  [[nodiscard]] bool hardware_synchronous() const noexcept override {
    return inner_->hardware_synchronous();
  }
  [[nodiscard]] TriggerMode mode() const noexcept override { return inner_->mode(); }

 protected:
  [[nodiscard]] Trigger& inner() noexcept { return *inner_; }
  [[nodiscard]] bool stopped() const noexcept { return stopped_.load(std::memory_order_acquire); }
  /// For sleeps that end early when stop() is called.
  [[nodiscard]] std::atomic<bool>& stop_flag() noexcept { return stopped_; }

 private:
  std::unique_ptr<Trigger> inner_;
  std::atomic<bool> stopped_{false};
};

}  // namespace omega
