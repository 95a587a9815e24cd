#include "acquisition/fifo_acquisition.hpp"

#include <stdexcept>
#include <string>

#include "mpu9150/mpu9150_registers.hpp"

namespace omega {
namespace {

/// Frames one turn can take: a whole FIFO of the smallest frame (the
/// accelerometer alone, 6 bytes).
constexpr std::size_t kFramesPerTurn = mpu9150::kFifoBytes / 6 + 1;

std::uint64_t get(const AcquisitionCounter& counter) noexcept {
  return counter.load(std::memory_order_relaxed);
}

}  // namespace

void validate(const FifoAcquisitionConfig& config) {
  const double period = config.alignment.nominal_period_ns;
  if (!(period > 0.0)) {
    throw std::invalid_argument("FIFO acquisition needs the chips' sample period (> 0)");
  }
  if (config.read_period_ns < 1'000'000 || config.read_period_ns > 50'000'000) {
    throw std::invalid_argument("sampling.read_period_ms = " +
                                std::to_string(static_cast<double>(config.read_period_ns) * 1e-6) +
                                " is outside 1 to 50 ms: shorter wakes the host for nothing, "
                                "longer comes near the 72 ms a full FIFO holds at 1 kHz");
  }
  if (config.edge_latency_ns < 0 || config.stall_timeout_ns <= config.read_period_ns) {
    throw std::invalid_argument(
        "FIFO acquisition: the edge latency must not be negative and the stall timeout must "
        "exceed the read period");
  }
}

FifoAcquisition::FifoAcquisition(Trigger& trigger, Mpu9150& first, Mpu9150& second, Clock& clock,
                                 FifoAcquisitionConfig config)
    : trigger_(trigger),
      chips_{&first, &second},
      clock_(clock),
      config_(config),
      pairing_(config.alignment),
      reads_(kFramesPerTurn),
      frames_(kFramesPerTurn) {
  validate(config_);
  for (const Mpu9150* chip : chips_) {
    if (!chip->config().fifo) {
      throw std::invalid_argument(
          "FIFO acquisition needs both chips configured to fill their FIFOs (Mpu9150Config::fifo)");
    }
  }
}

bool FifoAcquisition::wait_for_read() noexcept {
  if (config_.read_on_tick) {
    for (;;) {
      Tick tick;
      switch (trigger_.wait(tick, config_.stall_timeout_ns)) {
        case WaitResult::kStopped: return false;
        case WaitResult::kTimeout: bump(timeouts_); return true;
        case WaitResult::kError: bump(trigger_errors_); continue;
        case WaitResult::kTick: break;
      }
      bump(ticks_);
      if (tick.missed > 0) bump(late_wakeups_, tick.missed);
      add_strobe(tick);
      bump(wakeups_);
      return true;
    }
  }
  MonoNs now = clock_.now();
  if (next_read_ns_ == 0) next_read_ns_ = now + config_.read_period_ns;
  while (now < next_read_ns_) {
    Tick tick;
    const WaitResult result = trigger_.wait(tick, next_read_ns_ - now);
    if (result == WaitResult::kStopped) return false;
    if (result == WaitResult::kTick) {
      bump(ticks_);
      add_strobe(tick);
    } else if (result == WaitResult::kError) {
      bump(trigger_errors_);
    } else {
      break;  // the read's deadline
    }
    now = clock_.now();
  }
  now = clock_.now();
  next_read_ns_ += config_.read_period_ns;
  if (next_read_ns_ <= now) {
    // A whole period late (a stalled host): the FIFOs held the samples; the
    // reads go on from now rather than running back to back to catch up.
    bump(late_wakeups_);
    next_read_ns_ = now + config_.read_period_ns;
  }
  bump(wakeups_);
  return true;
}

void FifoAcquisition::add_strobe(const Tick& tick) noexcept {
  // The edge: the trigger's own uncertainty either side, and a kernel
  // stamp's latency before it.
  pairing_.add_strobe(tick.t_ns - tick.uncertainty_ns - config_.edge_latency_ns,
                      tick.t_ns + tick.uncertainty_ns);
}

bool FifoAcquisition::drain_turn(std::size_t chip, bool first) noexcept {
  Mpu9150& imu = *chips_[chip];
  const std::span<SensorRead> out(reads_.data(), std::min(reads_.size(), config_.turn_frames));
  const FifoDrain d = first ? imu.read_fifo(out) : imu.read_fifo_counted(out);
  switch (d.status) {
    case FifoDrainStatus::kOk:
    case FifoDrainStatus::kRestarted: break;
    case FifoDrainStatus::kOverflow: bump(overflows_[chip]); break;
    case FifoDrainStatus::kMisaligned: bump(misaligned_[chip]); break;
    case FifoDrainStatus::kFailed: bump(read_failures_[chip]); break;
    case FifoDrainStatus::kNotReady:
    case FifoDrainStatus::kNotFilling: bump(not_ready_[chip]); break;
  }
  if (d.frames == 0) return false;
  const bool restarted = d.status == FifoDrainStatus::kRestarted;
  if (restarted) {
    if (started_[chip]) {
      bump(restarts_[chip]);
      bump(recoveries_);
    }
    started_[chip] = true;
  }
  for (std::size_t i = 0; i < d.frames; ++i) {
    frames_[i] = FifoFrame{reads_[i].raw, reads_[i].si, reads_[i].fsync_tag, reads_[i].stale};
    if (reads_[i].stale) bump(stale_[chip]);
  }
  pairing_.add_batch({.chip = chip,
                      .restarted = restarted,
                      .counted_ns = d.count_read_ns,
                      .frames_left = d.frames_left,
                      .frames = std::span<const FifoFrame>(frames_.data(), d.frames)});
  bump(frames_drained_[chip], d.frames);
  drained_ns_[chip] = d.done_ns;
  last_frame_ns_ = d.done_ns;
  return d.frames_left > 0;
}

bool FifoAcquisition::read_turn(bool first) noexcept {
  for (std::size_t chip = 0; chip < 2; ++chip) {
    if (first || !caught_up_[chip]) caught_up_[chip] = !drain_turn(chip, first);
  }
  // The pairs this turn completed go on now, before the next turn's reads.
  pairing_.read_done(drained_ns_);
  if (!(caught_up_[0] && caught_up_[1])) return false;
  // The chips' health checks, and any recovery (a reset, a
  // reconfiguration), advance one step per read.
  for (Mpu9150* chip : chips_) chip->service();
  return true;
}

AcquireResult FifoAcquisition::next(SamplePair& out) noexcept {
  if (!streams_started_) {
    // The chips were brought up one after the other: the first one's FIFO
    // has been filling (and may have overflowed) while the second reset.
    // Both streams start here, together.
    for (Mpu9150* chip : chips_) (void)chip->restart_fifo();
    streams_started_ = true;
  }
  PairingNote note;
  while (!pairing_.next(out, note)) {
    // Both caught up: the last read is over, the next one begins.
    const bool first = caught_up_[0] && caught_up_[1];
    if (first && !wait_for_read()) return AcquireResult::kStopped;
    if (!read_turn(first)) continue;
    if (last_frame_ns_ == 0) last_frame_ns_ = clock_.now();
    if (clock_.now() - last_frame_ns_ > config_.stall_timeout_ns) {
      bump(timeouts_);
      last_frame_ns_ = clock_.now();
      return AcquireResult::kTimeout;
    }
  }
  if (note.lost > 0) bump(missed_, note.lost);
  if ((out.flags & kPairSensorFault) != 0) bump(sensor_faults_);
  bump(pairs_);
  return AcquireResult::kPair;
}

AcquisitionCounters FifoAcquisition::counters() const noexcept {
  AcquisitionCounters c;
  c.ticks = get(ticks_);
  c.pairs = get(pairs_);
  c.missed_ticks = get(missed_);
  c.sensor_faults = get(sensor_faults_);
  c.recoveries = get(recoveries_);
  c.timeouts = get(timeouts_);
  c.trigger_errors = get(trigger_errors_);
  for (std::size_t i = 0; i < 2; ++i) {
    c.read_failures[i] = get(read_failures_[i]);
    c.not_ready[i] = get(not_ready_[i]);
    c.stale[i] = get(stale_[i]);
  }
  return c;
}

FifoReaderCounters FifoAcquisition::reader_counters() const noexcept {
  FifoReaderCounters c;
  c.wakeups = get(wakeups_);
  c.late_wakeups = get(late_wakeups_);
  c.strobes = get(ticks_);
  for (std::size_t i = 0; i < 2; ++i) {
    c.frames[i] = get(frames_drained_[i]);
    c.overflows[i] = get(overflows_[i]);
    c.misaligned[i] = get(misaligned_[i]);
    c.restarts[i] = get(restarts_[i]);
  }
  return c;
}

}  // namespace omega
