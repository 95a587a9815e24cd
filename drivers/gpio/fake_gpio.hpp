// GPIO lines without hardware: the strobe wire of the simulated rig, and an
// edge source that behaves like the kernel's v1 event queue.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include "clock/clock.hpp"
#include "gpio/gpio_line.hpp"
#include "gpio/pwm_waveform.hpp"

namespace omega {

/// An output line whose level changes reach every listener, in the order they
/// were added: on the simulated rig the listeners are the fake chips'
/// set_fsync_level(), so the real gpio-out trigger strobes the fake chips.
/// Setting the level it already has changes nothing, as on a real line.
class FakeGpioOutputLine final : public GpioOutputLine {
 public:
  /// Must not throw: it is called from set(), which is noexcept.
  using Listener = std::function<void(bool level)>;

  explicit FakeGpioOutputLine(std::string name = "fake line", bool initial_high = false)
      : name_(std::move(name)), level_(initial_high) {}

  void add_listener(Listener listener) { listeners_.push_back(std::move(listener)); }
  /// The next n set() calls fail (return false) and leave the level alone.
  void fail_next_sets(int n) noexcept { failures_left_ = n; }

  bool set(bool high) noexcept override;
  [[nodiscard]] std::string describe() const override { return name_; }

  [[nodiscard]] bool level() const noexcept { return level_; }
  /// Level changes so far (a pulse is two).
  [[nodiscard]] std::uint64_t changes() const noexcept { return changes_; }

 private:
  std::string name_;
  bool level_;
  std::uint64_t changes_ = 0;
  int failures_left_ = 0;
  std::vector<Listener> listeners_;
};

/// Edges scheduled at given times on a Clock. wait() sleeps on the clock to
/// the next edge (on a ManualClock: jumps there). Like the kernel it only
/// reports the edge kinds that were requested, and like the v1 ABI it keeps at
/// most queue_capacity unread edges: edges arriving while the queue is full are
/// dropped without notice.
class FakeGpioEdgeInput final : public GpioEdgeInput {
 public:
  static constexpr std::size_t kKernelV1QueueCapacity = 16;

  FakeGpioEdgeInput(Clock& clock, GpioEdge requested,
                    std::size_t queue_capacity = kKernelV1QueueCapacity)
      : clock_(clock), requested_(requested), capacity_(queue_capacity) {}

  /// Edges must be scheduled in time order.
  void schedule_edge(MonoNs t_ns, bool rising);
  /// count edges, first at first_ns, then every period_ns.
  void schedule_edges(MonoNs first_ns, MonoNs period_ns, std::size_t count, bool rising);
  /// The next wait() returns kError.
  void fail_next_wait() noexcept { fail_next_ = true; }

  GpioWaitResult wait(GpioEdgeEvent& out, MonoNs timeout_ns) noexcept override;
  void interrupt() noexcept override { interrupted_.store(true, std::memory_order_release); }
  [[nodiscard]] std::string describe() const override { return "fake edge input"; }

  /// Edges lost to a full queue so far.
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }
  [[nodiscard]] std::size_t pending() const noexcept { return edges_.size(); }

 private:
  void drop_overflow(MonoNs now) noexcept;

  Clock& clock_;
  GpioEdge requested_;
  std::size_t capacity_;
  std::deque<GpioEdgeEvent> edges_;
  std::atomic<bool> interrupted_{false};
  bool fail_next_ = false;
  std::uint64_t dropped_ = 0;
};

/// The looped-back input of a hardware PWM (trigger.mode = "pwm" on the
/// simulated rig): each rising edge of `wave`, stamped as the kernel stamps
/// it, up to max_stamp_latency_ns after the edge (pseudo-random, from
/// `seed`). Edges are made as time passes, for as long as it runs; like the
/// kernel's queue it keeps at most queue_capacity unread edges and drops the
/// later ones.
class FakePwmEdgeInput final : public GpioEdgeInput {
 public:
  FakePwmEdgeInput(Clock& clock, const PwmWaveform& wave, MonoNs max_stamp_latency_ns,
                   std::uint64_t seed,
                   std::size_t queue_capacity = FakeGpioEdgeInput::kKernelV1QueueCapacity);

  GpioWaitResult wait(GpioEdgeEvent& out, MonoNs timeout_ns) noexcept override;
  void interrupt() noexcept override { interrupted_.store(true, std::memory_order_release); }
  [[nodiscard]] std::string describe() const override { return "simulated PWM loop-back input"; }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }

 private:
  /// The k-th edge's kernel stamp.
  [[nodiscard]] MonoNs stamp(std::int64_t k) const noexcept;
  /// Queues the edges stamped by `now` (dropping what the queue cannot hold).
  void arrive(MonoNs now) noexcept;

  Clock& clock_;
  PwmWaveform wave_;
  MonoNs max_latency_ns_;
  std::uint64_t seed_;
  std::size_t capacity_;
  std::deque<GpioEdgeEvent> queued_;
  std::int64_t next_edge_ = 0;  ///< the first edge not yet queued or dropped
  std::atomic<bool> interrupted_{false};
  std::uint64_t dropped_ = 0;
};

}  // namespace omega
