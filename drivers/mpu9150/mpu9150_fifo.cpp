// The driver's FIFO mode: starting a stream and draining whole frames.
#include <algorithm>

#include "i2c/i2c_timing.hpp"
#include "mpu9150/mpu9150.hpp"
#include "mpu9150/mpu9150_registers.hpp"

namespace omega {

namespace reg = mpu9150;

namespace {

// An empty FIFO this long (and for this many sample periods) is a chip that
// stopped sampling, not a drain that came early.
constexpr MonoNs kFifoStallNs = 50'000'000;
constexpr double kFifoStallPeriods = 8.0;
/// The share of the time a FIFO takes to fill within which frames it
/// counted are still read without counting again: room for the chips'
/// clocks running up to a few percent fast.
constexpr double kFifoFillMargin = 0.8;

}  // namespace

FifoDrainCost fifo_drain_cost(std::size_t frame_bytes, std::size_t frames,
                              bool long_reads) noexcept {
  FifoDrainCost cost{.bits = i2c_timing::read_block_bits(2), .transfers = 1};
  const std::size_t bytes = frame_bytes * frames;
  if (bytes == 0 || frame_bytes == 0) return cost;
  if (long_reads) {
    cost.bits += i2c_timing::read_block_bits(bytes);
    ++cost.transfers;
    return cost;
  }
  const std::size_t chunk = std::max<std::size_t>(1, kI2cMaxBlock / frame_bytes) * frame_bytes;
  for (std::size_t at = 0; at < bytes; at += chunk) {
    cost.bits += i2c_timing::read_block_bits(std::min(chunk, bytes - at));
    ++cost.transfers;
  }
  return cost;
}

FifoDrainCost fifo_read_cost(std::size_t frame_bytes, std::size_t frames, bool long_reads,
                             std::size_t turn_frames) noexcept {
  // One FIFO_COUNT read, then each turn's data alone.
  const FifoDrainCost count = fifo_drain_cost(frame_bytes, 0, long_reads);
  FifoDrainCost total = count;
  const std::size_t turn = std::max<std::size_t>(1, turn_frames);
  for (std::size_t left = frames; left > 0;) {
    const std::size_t n = std::min(turn, left);
    const FifoDrainCost one = fifo_drain_cost(frame_bytes, n, long_reads);
    total.bits += one.bits - count.bits;
    total.transfers += one.transfers - count.transfers;
    left -= n;
  }
  return total;
}

I2cStatus Mpu9150::restart_fifo() noexcept {
  const I2cStatus s =
      bus_.write_byte(config_.address, reg::kRegUserCtrl,
                      static_cast<std::uint8_t>(plan_.user_ctrl | reg::kUserCtrlFifoReset));
  if (s != I2cStatus::kOk) return s;
  ++counters_.fifo_resets;
  fifo_fresh_ = true;
  fifo_counted_left_ = 0;
  fifo_reset_due_ = false;
  last_fifo_frame_ns_ = clock_.now();
  return s;
}

I2cStatus Mpu9150::read_fifo_bytes(std::span<std::uint8_t> bytes) noexcept {
  if (bus_.has_long_reads()) return bus_.read_long(config_.address, reg::kRegFifoRw, bytes);
  // SMBus block reads of whole frames, so a failure cuts between two.
  const std::size_t chunk = kI2cMaxBlock / plan_.fifo_frame_bytes * plan_.fifo_frame_bytes;
  for (std::size_t at = 0; at < bytes.size(); at += chunk) {
    const I2cStatus s = bus_.read_block(config_.address, reg::kRegFifoRw,
                                        bytes.subspan(at, std::min(chunk, bytes.size() - at)));
    if (s != I2cStatus::kOk) return s;
  }
  return I2cStatus::kOk;
}

FifoDrain Mpu9150::read_fifo(std::span<SensorRead> out) noexcept {
  FifoDrain drain;
  if (state_ != Mpu9150State::kRunning || plan_.fifo_frame_bytes == 0) return drain;
  const unsigned address = config_.address;
  const char* bus = bus_name_.c_str();
  auto failed = [&](I2cStatus s) {
    note_failed_transfer(s);
    drain.done_ns = clock_.now();
    drain.status = FifoDrainStatus::kFailed;
    return drain;
  };
  if (fifo_reset_due_) {
    if (const I2cStatus s = restart_fifo(); s != I2cStatus::kOk) return failed(s);
  }
  std::array<std::uint8_t, 2> count_bytes{};  // high first: reading it latches both (RM 4.30)
  if (const I2cStatus s = bus_.read_block(config_.address, reg::kRegFifoCountH, count_bytes);
      s != I2cStatus::kOk) {
    return failed(s);
  }
  consecutive_failures_ = 0;
  drain.count_read_ns = clock_.now();
  drain.done_ns = drain.count_read_ns;
  const std::size_t count = (static_cast<std::size_t>(count_bytes[0]) << 8) | count_bytes[1];
  const std::size_t frame = plan_.fifo_frame_bytes;

  // A FIFO that cannot take one more frame has lost samples, or loses them
  // while this drain reads its head: its stream is broken either way.
  const bool overflow = count > reg::kFifoBytes - frame;
  if (overflow || count % frame != 0) {
    if (overflow) {
      ++counters_.fifo_overflows;
      set_last_error(
          "the FIFO of 0x%02X on %s overflowed (%zu bytes held): samples were lost because it "
          "was not read in time; it was reset. Shorten the read period or lower the rate",
          address, bus, count);
    } else {
      ++counters_.fifo_misaligned;
      set_last_error(
          "the FIFO of 0x%02X on %s held %zu bytes, not a whole number of %zu-byte samples: "
          "its frame boundary is lost; it was reset",
          address, bus, count, frame);
    }
    if (const I2cStatus s = restart_fifo(); s != I2cStatus::kOk) {
      fifo_reset_due_ = true;
      return failed(s);
    }
    drain.done_ns = clock_.now();
    drain.status = overflow ? FifoDrainStatus::kOverflow : FifoDrainStatus::kMisaligned;
    return drain;
  }
  if (count == 0) {
    const MonoNs stall = std::max(
        kFifoStallNs, static_cast<MonoNs>(kFifoStallPeriods * 1e9 / sample_rate_hz(config_)));
    if (drain.count_read_ns - last_fifo_frame_ns_ > stall) {
      set_last_error(
          "the FIFO of 0x%02X on %s has stayed empty for %lld ms: the chip stopped sampling "
          "(a reset, or its clock); resetting and reconfiguring it",
          address, bus,
          static_cast<long long>((drain.count_read_ns - last_fifo_frame_ns_) / 1'000'000));
      begin_recovery();
      drain.status = FifoDrainStatus::kNotFilling;
      return drain;
    }
    drain.status = FifoDrainStatus::kOk;
    return drain;
  }

  fifo_counted_left_ = count / frame;
  fifo_counted_ns_ = drain.count_read_ns;
  return read_counted(out, drain);
}

FifoDrain Mpu9150::read_fifo_counted(std::span<SensorRead> out) noexcept {
  FifoDrain drain;
  if (state_ != Mpu9150State::kRunning || plan_.fifo_frame_bytes == 0 || fifo_reset_due_) {
    fifo_counted_left_ = 0;
  }
  if (fifo_counted_left_ == 0) {
    drain.count_read_ns = fifo_counted_ns_;
    drain.done_ns = clock_.now();
    drain.status = FifoDrainStatus::kOk;
    return drain;
  }
  // A full FIFO drops its oldest bytes one by one, so frames counted before
  // it filled up are no longer where the count put them: a reader held up
  // for that long (a host stall within a read) counts again, which sees it.
  const std::size_t frame = plan_.fifo_frame_bytes;
  const double room = static_cast<double>((reg::kFifoBytes - frame) / frame - fifo_counted_left_);
  const double fill_ns = kFifoFillMargin * room * 1e9 / sample_rate_hz(config_);
  if (static_cast<double>(clock_.now() - fifo_counted_ns_) > fill_ns) return read_fifo(out);
  drain.count_read_ns = fifo_counted_ns_;
  return read_counted(out, drain);
}

FifoDrain Mpu9150::read_counted(std::span<SensorRead> out, FifoDrain drain) noexcept {
  const std::size_t frame = plan_.fifo_frame_bytes;
  drain.frames = std::min(fifo_counted_left_, out.size());
  drain.frames_left = fifo_counted_left_ - drain.frames;
  fifo_counted_left_ = drain.frames_left;
  const std::span<std::uint8_t> bytes(fifo_bytes_.data(), drain.frames * frame);
  if (const I2cStatus s = read_fifo_bytes(bytes); s != I2cStatus::kOk) {
    // How much a failed transfer popped is unknown: nothing read is used,
    // and the stream starts again after a reset.
    fifo_reset_due_ = true;
    fifo_counted_left_ = 0;
    note_failed_transfer(s);
    drain.frames = 0;
    drain.frames_left = 0;
    drain.done_ns = clock_.now();
    drain.status = FifoDrainStatus::kFailed;
    return drain;
  }
  drain.done_ns = clock_.now();
  last_fifo_frame_ns_ = drain.done_ns;
  for (std::size_t i = 0; i < drain.frames; ++i) {
    const std::span<std::uint8_t> one = bytes.subspan(i * frame, frame);
    parse_block(one, out[i]);  // clears the FSYNC latch: a stuck chip may still latch strobes
    out[i].done_ns = drain.done_ns;
    out[i].stale = frozen_after(one);
  }
  counters_.fifo_frames += drain.frames;
  counters_.reads += drain.frames;
  drain.status = fifo_fresh_ ? FifoDrainStatus::kRestarted : FifoDrainStatus::kOk;
  fifo_fresh_ = false;
  report_recovered_ = false;
  return drain;
}

}  // namespace omega
