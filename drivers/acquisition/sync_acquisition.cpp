#include "acquisition/sync_acquisition.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace omega {
namespace {

std::string us(MonoNs ns) {
  return std::to_string(ns / 1000) + " us";
}

bool usable(SensorReadStatus status) noexcept {
  return status == SensorReadStatus::kOk || status == SensorReadStatus::kRecovered;
}

}  // namespace

std::string_view to_string(AcquireResult result) noexcept {
  switch (result) {
    case AcquireResult::kPair: return "pair";
    case AcquireResult::kTimeout: return "timeout";
    case AcquireResult::kStopped: return "stopped";
    case AcquireResult::kTriggerError: return "trigger error";
  }
  return "unknown";
}

SyncAcquisition::SyncAcquisition(Trigger& trigger, Sensor& first, Sensor& second, Clock& clock,
                                 AcquisitionConfig config)
    : trigger_(trigger),
      sensors_{&first, &second},
      clock_(clock),
      config_(config),
      hardware_sync_(trigger.hardware_synchronous()) {
  if (&first == &second) {
    throw std::invalid_argument("acquisition needs two different sensors, got the same one twice");
  }
  if (config_.tick_timeout_ns <= 0) {
    throw std::invalid_argument("acquisition tick timeout must be positive");
  }
  if (config_.tick_period_ns <= 0) {
    throw std::invalid_argument(
        "acquisition tick period must be positive: it is the deadline that tells an overrun");
  }
  if (config_.read_delay_ns < 0 || config_.read_delay_ns >= config_.tick_period_ns) {
    throw std::invalid_argument(
        "read delay " + us(config_.read_delay_ns) + " must be in [0, tick period " +
        us(config_.tick_period_ns) +
        "): the reads of a tick would start after the next one; lower [sampling] rate_hz "
        "(plan_sync_timing gives the highest rate that works)");
  }
  if (hardware_sync_ && config_.sample_period_ns > 0 &&
      config_.read_delay_ns < config_.sample_period_ns) {
    throw std::invalid_argument(
        "read delay " + us(config_.read_delay_ns) + " is shorter than one internal sample period " +
        us(config_.sample_period_ns) +
        " of the chips: a sample read that early may predate the strobe, and its FSYNC tag would "
        "prove nothing; use plan_sync_timing().read_delay_ns");
  }
}

AcquireResult SyncAcquisition::next(SamplePair& out) noexcept {
  Tick tick;
  switch (trigger_.wait(tick, config_.tick_timeout_ns)) {
    case WaitResult::kTick: break;
    case WaitResult::kTimeout: bump(timeouts_); return AcquireResult::kTimeout;
    case WaitResult::kStopped: return AcquireResult::kStopped;
    case WaitResult::kError: bump(trigger_errors_); return AcquireResult::kTriggerError;
  }
  bump(ticks_);
  std::uint32_t flags = hardware_sync_ ? kPairHardwareSync : 0u;
  if (tick.missed > 0) {
    flags |= kPairAfterMissedTick;
    bump(missed_ticks_, tick.missed);
  }
  if (previous_tick_ns_ != 0) {
    const MonoNs promised = static_cast<MonoNs>(tick.missed + 1) * config_.tick_period_ns;
    const MonoNs error = std::abs(tick.t_ns - previous_tick_ns_ - promised);
    tick_interval_error_.record(error);
    if (error > config_.tick_period_ns / 4) {
      flags |= kPairIrregularTick;
      bump(irregular_ticks_);
    }
  }
  previous_tick_ns_ = tick.t_ns;

  // Back to back, the first sensor first: the order the timing plan assumes.
  clock_.sleep_until(tick.t_ns + config_.read_delay_ns);
  std::array<SensorRead, 2> reads{};
  std::array<SensorReadStatus, 2> status{};
  status[0] = sensors_[0]->read(reads[0]);
  status[1] = sensors_[1]->read(reads[1]);
  const MonoNs reads_end = clock_.now();
  sensors_[0]->service();
  sensors_[1]->service();

  // Judged by when the reads ended, which is no earlier than either read's
  // start: a read that began after the window always counts.
  if (hardware_sync_ && config_.tag_window_ns > 0 &&
      reads_end > tick.t_ns + config_.tag_window_ns) {
    bump(late_pairs_);
  }
  if (reads_end > tick.t_ns + config_.tick_period_ns) {
    flags |= kPairOverrun;
    bump(overruns_);
  }

  out.seq = next_seq_++;
  out.tick_ns = tick.t_ns;
  for (std::size_t i = 0; i < 2; ++i) {
    out.read_done_ns[i] = reads[i].done_ns;
    switch (status[i]) {
      case SensorReadStatus::kOk: break;
      case SensorReadStatus::kRecovered:
        flags |= kPairSensorRecovered;
        bump(recoveries_);
        break;
      case SensorReadStatus::kFailed: bump(read_failures_[i]); break;
      case SensorReadStatus::kNotReady: bump(not_ready_[i]); break;
      case SensorReadStatus::kStale: bump(stale_[i]); break;
    }
    if (usable(status[i])) {
      out.raw[i] = reads[i].raw;
      out.imu[i] = reads[i].si;
      out.fsync_tag[i] = reads[i].fsync_tag != 0 ? 1 : 0;
    } else {
      out.raw[i] = RawImu{};
      out.imu[i] = ImuSample{};
      out.fsync_tag[i] = 0;
    }
  }

  if (!usable(status[0]) || !usable(status[1])) {
    flags |= kPairSensorFault;
    bump(sensor_faults_);
  } else {
    const bool disagree = out.fsync_tag[0] != out.fsync_tag[1];
    const bool missing = hardware_sync_ && (out.fsync_tag[0] == 0 || out.fsync_tag[1] == 0);
    if (disagree || missing) {
      flags |= kPairTagMismatch;
      bump(misaligned_);
    }
    skew_.record(reads[1].done_ns - reads[0].done_ns);
  }
  out.flags = flags;
  bump(pairs_);
  return AcquireResult::kPair;
}

AcquisitionCounters SyncAcquisition::counters() const noexcept {
  constexpr auto kRelaxed = std::memory_order_relaxed;
  AcquisitionCounters c;
  c.ticks = ticks_.load(kRelaxed);
  c.pairs = pairs_.load(kRelaxed);
  c.misaligned_pairs = misaligned_.load(kRelaxed);
  c.late_pairs = late_pairs_.load(kRelaxed);
  c.missed_ticks = missed_ticks_.load(kRelaxed);
  c.overruns = overruns_.load(kRelaxed);
  c.sensor_faults = sensor_faults_.load(kRelaxed);
  for (std::size_t i = 0; i < 2; ++i) {
    c.read_failures[i] = read_failures_[i].load(kRelaxed);
    c.not_ready[i] = not_ready_[i].load(kRelaxed);
    c.stale[i] = stale_[i].load(kRelaxed);
  }
  c.recoveries = recoveries_.load(kRelaxed);
  c.timeouts = timeouts_.load(kRelaxed);
  c.trigger_errors = trigger_errors_.load(kRelaxed);
  c.irregular_ticks = irregular_ticks_.load(kRelaxed);
  c.skew = skew_.stats();
  c.tick_interval_error = tick_interval_error_.stats();
  return c;
}

}  // namespace omega
