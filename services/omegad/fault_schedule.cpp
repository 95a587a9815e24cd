#include "omegad/fault_schedule.hpp"

#include <limits>

#include "gpio/stoppable_sleep.hpp"

#include "i2c/fake_i2c_bus.hpp"
#include "mpu9150/fake_mpu9150.hpp"
#include "omega/sim/noise.hpp"

namespace omega::service {
namespace {

constexpr double kShockMps2 = 20.0 * kStandardGravity;
/// How long a timed-out transfer holds the bus. Linux adapters give up after
/// their own time-out; 1 ms keeps the cycle inside a 400 Hz period while
/// still costing the sampling loop real time per failed transfer.
constexpr MonoNs kTimeoutHoldNs = 1'000'000;

MonoNs seconds_to_ns(double s) {
  return static_cast<MonoNs>(s * 1e9);
}

/// A fault knob's count meaning "until switched off" (FakeI2cBus and
/// FakeMpu9150 count in transfers and strobes).
constexpr std::uint32_t kUntilOff = std::numeric_limits<std::uint32_t>::max();

}  // namespace

std::string_view to_string(FaultPhase phase) noexcept {
  switch (phase) {
    case FaultPhase::kPending: return "pending";
    case FaultPhase::kActive: return "active";
    case FaultPhase::kCleared: return "cleared";
  }
  return "?";
}

ImuSample ShockableSource::sample(MonoNs t) {
  ImuSample s = inner_.sample(t);
  if (shock_.load(std::memory_order_relaxed)) s.accel_mps2.x() += kShockMps2;
  return s;
}

FaultInjectingTrigger::FaultInjectingTrigger(std::unique_ptr<Trigger> inner, Clock& clock,
                                             MonoNs start_ns, MonoNs period_ns,
                                             const std::vector<SimFault>& faults,
                                             FaultTargets targets)
    : TriggerDecorator(std::move(inner)),
      clock_(clock),
      period_ns_(period_ns),
      targets_(targets),
      slots_(std::make_unique<Slot[]>(faults.size())),
      count_(faults.size()) {
  for (std::size_t i = 0; i < count_; ++i) {
    Slot& slot = slots_[i];
    slot.spec = faults[i];
    slot.on_ns = start_ns + seconds_to_ns(faults[i].at_s);
    slot.off_ns = slot.on_ns + seconds_to_ns(faults[i].for_s);
  }
}

void FaultInjectingTrigger::switch_fault(const Slot& slot, bool on) noexcept {
  const auto i = static_cast<std::size_t>(slot.spec.sensor - 1);
  const std::uint8_t address = targets_.addresses[i];
  FakeI2cBus& bus = *targets_.bus;
  FakeMpu9150& chip = *targets_.chips[i];
  switch (slot.spec.kind) {
    case SimFaultKind::kNack: bus.nack_address(address, on ? kUntilOff : 0); break;
    case SimFaultKind::kTimeout: bus.timeout(address, on ? kUntilOff : 0, kTimeoutHoldNs); break;
    case SimFaultKind::kReset:
      if (on) chip.brown_out();
      break;
    case SimFaultKind::kVanish:
      if (on) {
        bus.vanish(address);
      } else {
        bus.reappear(address, /*power_cycled=*/true);
      }
      break;
    case SimFaultKind::kStuck: chip.set_stuck_output(on); break;
    case SimFaultKind::kSaturate: targets_.sources[i]->set_shock(on); break;
    case SimFaultKind::kFsync: chip.miss_strobes(on ? kUntilOff : 0); break;
    case SimFaultKind::kJitter:
      jitter_ns_ = on ? static_cast<MonoNs>(slot.spec.jitter_us * 1e3) : 0;
      break;
  }
}

bool FaultInjectingTrigger::delay_next_tick() noexcept {
  delay_ns_ = 0;
  if (jitter_ns_ <= 0 || schedule_origin_ns_ == 0) return true;
  const auto span = static_cast<std::uint64_t>(jitter_ns_) + 1;
  delay_ns_ = static_cast<MonoNs>(sim::splitmix64(++draws_) % span);
  const MonoNs deadline = schedule_origin_ns_ + static_cast<MonoNs>(next_index_) * period_ns_;
  return sleep_until_unless_stopped(clock_, deadline + delay_ns_, stop_flag(), kDefaultStopPollNs);
}

WaitResult FaultInjectingTrigger::wait(Tick& tick, MonoNs timeout_ns) noexcept {
  if (!delay_next_tick()) return WaitResult::kStopped;
  const WaitResult result = inner().wait(tick, timeout_ns);
  if (result != WaitResult::kTick) return result;
  // A tick the delay pushed past the inner trigger's lateness bound was
  // missed: this one came on time.
  const MonoNs delay = tick.missed > 0 ? 0 : delay_ns_;
  const MonoNs origin = tick.t_ns - delay - static_cast<MonoNs>(tick.index) * period_ns_;
  if (schedule_origin_ns_ == 0 || origin < schedule_origin_ns_) schedule_origin_ns_ = origin;
  next_index_ = tick.index + 1;
  // Between the strobe and this tick's reads: each fault switched here acts
  // on this pair's transfers first.
  const MonoNs now = clock_.now();
  for (std::size_t i = 0; i < count_; ++i) {
    Slot& slot = slots_[i];
    FaultPhase phase = slot.phase.load(std::memory_order_relaxed);
    if (phase == FaultPhase::kPending && now >= slot.on_ns) {
      switch_fault(slot, true);
      slot.applied_ns.store(now, std::memory_order_relaxed);
      phase = FaultPhase::kActive;
      slot.phase.store(phase, std::memory_order_release);
    }
    if (phase != FaultPhase::kActive) continue;
    const bool reset = slot.spec.kind == SimFaultKind::kReset;
    if (!reset && now >= slot.off_ns) {
      // Cleared before this tick's transfers: this pair is not covered.
      switch_fault(slot, false);
      slot.cleared_ns.store(now, std::memory_order_relaxed);
      slot.phase.store(FaultPhase::kCleared, std::memory_order_release);
      continue;
    }
    slot.ticks.fetch_add(1, std::memory_order_relaxed);
    if (reset) {
      // A brown-out is one event: it covers the tick it lands on.
      slot.cleared_ns.store(now, std::memory_order_relaxed);
      slot.phase.store(FaultPhase::kCleared, std::memory_order_release);
    }
  }
  return result;
}

FaultProgress FaultInjectingTrigger::progress(std::size_t index) const noexcept {
  const Slot& slot = slots_[index];
  FaultProgress p;
  p.spec = slot.spec;
  p.phase = slot.phase.load(std::memory_order_acquire);
  p.ticks = slot.ticks.load(std::memory_order_relaxed);
  p.applied_ns = slot.applied_ns.load(std::memory_order_relaxed);
  p.cleared_ns = slot.cleared_ns.load(std::memory_order_relaxed);
  return p;
}

}  // namespace omega::service
