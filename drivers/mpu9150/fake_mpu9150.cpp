#include "mpu9150/fake_mpu9150.hpp"

#include <algorithm>
#include <cmath>

#include "i2c/i2c_timing.hpp"
#include "omega/units.hpp"

namespace omega {

namespace reg = mpu9150;

namespace {

// If the chip was not looked at for longer than this many samples, the older
// ones are only counted: nobody could have read them.
constexpr std::uint64_t kMaxCatchUpSamples = 4096;
constexpr double kAuxBusHz = 400'000.0;  // I2C_MST_CLK 13, what the driver sets

MonoNs aux_bits_ns(std::uint32_t bits) noexcept {
  return static_cast<MonoNs>(std::llround(bits * 1e9 / kAuxBusHz));
}

/// Runs visit(offset, length) over the EXT_SENS_DATA bytes of each slave
/// whose data FIFO_EN sends to the FIFO. EXT_SENS_DATA is allotted to the
/// enabled read slaves in slave order (RM 4.20); slaves 0-2 have a FIFO_EN
/// bit each (RM 4.6).
template <typename Visit>
void for_each_fifo_slave(const std::array<std::uint8_t, reg::kRegisterCount>& regs, Visit visit) {
  constexpr std::size_t kExtSensBytes = reg::kRegExtSensData23 - reg::kRegExtSensData00 + 1;
  std::size_t offset = 0;
  for (int slave = 0; slave < 4 && offset < kExtSensBytes; ++slave) {
    const auto base = static_cast<std::size_t>(reg::kRegI2cSlv0Addr + 3 * slave);
    const std::uint8_t ctrl = regs[base + 2];
    const std::size_t length = ctrl & reg::kSlvCtrlLenMask;
    if ((ctrl & reg::kSlvCtrlEn) == 0 || length == 0 || (regs[base] & reg::kSlvAddrRead) == 0) {
      continue;
    }
    if (slave < 3 && (regs[reg::kRegFifoEn] & (1u << slave)) != 0) {
      visit(offset, std::min(length, kExtSensBytes - offset));
    }
    offset += length;
  }
}

}  // namespace

FakeMpu9150::FakeMpu9150(Clock& clock, ImuSignalSource* source, FakeMpu9150Options options)
    : clock_(clock), source_(source), options_(options), ak_(clock, options.magnetometer) {
  load_reset_values();
  reanchor(clock_.now());
}

void FakeMpu9150::load_reset_values() noexcept {
  regs_.fill(0x00);
  regs_[reg::kRegPwrMgmt1] = reg::kPwrMgmt1Reset;
  regs_[reg::kRegWhoAmI] = options_.who_am_i;
  clear_fifo();
  fsync_latch_ = false;
  have_held_sample_ = false;
}

bool FakeMpu9150::sampling() const noexcept {
  if (resetting_) return false;
  const std::uint8_t pwr = regs_[reg::kRegPwrMgmt1];
  if ((pwr & reg::kPwrMgmt1Sleep) != 0) return false;
  const std::uint8_t clksel = pwr & reg::kPwrMgmt1ClkselMask;
  if (clksel == reg::kClkselStop || clksel == 6) return false;
  if (clksel == reg::kClkselPllExternal32k768 || clksel == reg::kClkselPllExternal19M2) {
    return options_.clkin_error_ppm.has_value();
  }
  return true;
}

double FakeMpu9150::compute_period_ns() const noexcept {
  if (!sampling()) return 0.0;
  const std::uint8_t dlpf = regs_[reg::kRegConfig] & reg::kConfigDlpfMask;
  const double gyro_rate = (dlpf >= 1 && dlpf <= reg::kDlpfMaxEnabled)
                               ? reg::kGyroOutputRateDlpfOnHz
                               : reg::kGyroOutputRateDlpfOffHz;
  const std::uint8_t clksel = regs_[reg::kRegPwrMgmt1] & reg::kPwrMgmt1ClkselMask;
  const bool clkin =
      clksel == reg::kClkselPllExternal32k768 || clksel == reg::kClkselPllExternal19M2;
  const double ppm = clkin ? options_.clkin_error_ppm.value_or(0.0) : options_.clock_error_ppm;
  const double rate = gyro_rate / (1.0 + regs_[reg::kRegSmplrtDiv]) * (1.0 + ppm * 1e-6);
  return 1e9 / rate;
}

void FakeMpu9150::reanchor(MonoNs t) noexcept {
  anchor_ns_ = t;
  next_index_ = 1;
  period_ns_ = compute_period_ns();
}

void FakeMpu9150::finish_reset_if_due(MonoNs t) noexcept {
  if (!resetting_ || t < reset_done_ns_) return;
  resetting_ = false;
  load_reset_values();
  reanchor(reset_done_ns_);  // asleep after reset: the clock stays stopped
}

void FakeMpu9150::advance_to(MonoNs t) noexcept {
  finish_reset_if_due(t);
  if (period_ns_ <= 0.0) return;
  const double elapsed = static_cast<double>(t - anchor_ns_);
  if (elapsed < next_index_ * period_ns_) return;
  const auto last_index = static_cast<std::uint64_t>(std::floor(elapsed / period_ns_));
  std::uint64_t pending = last_index - next_index_ + 1;
  if (pending > kMaxCatchUpSamples) {
    const std::uint64_t skipped = pending - kMaxCatchUpSamples;
    samples_taken_ += skipped;
    next_index_ += skipped;
    last_sample_ns_ =
        anchor_ns_ + static_cast<MonoNs>(std::llround((next_index_ - 1) * period_ns_));
    fsync_latch_ = fsync_pin_ && !ignoring_strobe_;
    pending = kMaxCatchUpSamples;
  }
  for (; next_index_ <= last_index; ++next_index_) {
    const MonoNs ts = anchor_ns_ + static_cast<MonoNs>(std::llround(next_index_ * period_ns_));
    take_sample(ts, last_index - next_index_);
  }
}

void FakeMpu9150::take_sample(MonoNs t, std::uint64_t samples_after) noexcept {
  ++samples_taken_;
  // The latch is sampled into the data, then follows the pin again (RM 4.3):
  // driven by a PWM, it holds a rise since the last sample or the pin's
  // level then.
  const bool tag = fsync_wave_ ? fsync_wave_->level_at(last_sample_ns_) ||
                                     fsync_wave_->rises_in(last_sample_ns_, t)
                               : fsync_latch_;
  fsync_latch_ = fsync_pin_ && !ignoring_strobe_;
  last_sample_ns_ = t;

  // Only what a host can still read is computed: the newest sample of a
  // batch, and the samples whose bytes the FIFO holds after it. The bytes of
  // older ones go into the FIFO too, but later samples push all of them out.
  const bool to_fifo = fifo_accepting();
  const bool readable =
      samples_after == 0 || (to_fifo && samples_after <= reg::kFifoBytes / fifo_frame_bytes());
  if (readable) {
    if (!stuck_ || !have_held_sample_) {
      ImuSample analog;
      analog.temperature_c = 25.0;
      if (source_ != nullptr) analog = source_->sample(t);
      const auto afs =
          static_cast<AccelRange>((regs_[reg::kRegAccelConfig] >> reg::kFullScaleShift) & 3);
      const auto fs =
          static_cast<GyroRange>((regs_[reg::kRegGyroConfig] >> reg::kFullScaleShift) & 3);
      held_sample_ = quantize(analog, afs, fs);
      have_held_sample_ = true;
    }
    write_sample_registers(held_sample_);
    const auto ext_sync = static_cast<std::uint8_t>(
        (regs_[reg::kRegConfig] & reg::kConfigExtSyncMask) >> reg::kConfigExtSyncShift);
    if (const std::uint8_t r = reg::fsync_latch_register(ext_sync); r != 0) {
      regs_[r] = static_cast<std::uint8_t>((regs_[r] & 0xFE) | (tag ? 1 : 0));
    }
  }
  if ((regs_[reg::kRegIntEnable] & reg::kIntDataRdy) != 0) {
    regs_[reg::kRegIntStatus] |= reg::kIntDataRdy;
  }
  if ((regs_[reg::kRegUserCtrl] & reg::kUserCtrlI2cMstEn) != 0) run_master(t);
  if (to_fifo) push_fifo_frame();
}

// ------------------------------------------------------------------ FIFO

std::size_t FakeMpu9150::fifo_frame_bytes() const noexcept {
  const std::uint8_t en = regs_[reg::kRegFifoEn];
  std::size_t bytes = 0;
  if ((en & reg::kFifoEnAccel) != 0) bytes += 6;
  if ((en & reg::kFifoEnTemp) != 0) bytes += 2;
  for (const std::uint8_t axis : {reg::kFifoEnXg, reg::kFifoEnYg, reg::kFifoEnZg}) {
    if ((en & axis) != 0) bytes += 2;
  }
  for_each_fifo_slave(regs_, [&bytes](std::size_t, std::size_t length) { bytes += length; });
  return bytes;
}

bool FakeMpu9150::fifo_accepting() const noexcept {
  return (regs_[reg::kRegUserCtrl] & reg::kUserCtrlFifoEn) != 0 && fifo_frame_bytes() > 0;
}

void FakeMpu9150::push_fifo_frame() noexcept {
  const std::uint8_t en = regs_[reg::kRegFifoEn];
  bool dropped = false;
  auto push = [&](std::size_t first, std::size_t length) {
    for (std::size_t i = 0; i < length; ++i) dropped = push_fifo_byte(regs_[first + i]) || dropped;
  };
  // Register order (RM 4.31): ACCEL_XOUT_H..ACCEL_ZOUT_L, TEMP_OUT, GYRO_X,
  // Y, Z, then EXT_SENS_DATA.
  if ((en & reg::kFifoEnAccel) != 0) push(reg::kRegAccelXoutH, 6);
  if ((en & reg::kFifoEnTemp) != 0) push(reg::kRegTempOutH, 2);
  if ((en & reg::kFifoEnXg) != 0) push(reg::kRegGyroXoutH, 2);
  if ((en & reg::kFifoEnYg) != 0) push(reg::kRegGyroXoutH + 2u, 2);
  if ((en & reg::kFifoEnZg) != 0) push(reg::kRegGyroXoutH + 4u, 2);
  for_each_fifo_slave(regs_, [&push](std::size_t offset, std::size_t length) {
    push(reg::kRegExtSensData00 + offset, length);
  });
  if (!dropped) return;
  ++fifo_overflows_;
  if ((regs_[reg::kRegIntEnable] & reg::kIntFifoOflow) != 0) {
    regs_[reg::kRegIntStatus] |= reg::kIntFifoOflow;
  }
}

bool FakeMpu9150::push_fifo_byte(std::uint8_t byte) noexcept {
  bool dropped = false;
  if (fifo_size_ == reg::kFifoBytes) {  // the oldest byte goes (RM 4.31)
    fifo_head_ = (fifo_head_ + 1) % reg::kFifoBytes;
    --fifo_size_;
    dropped = true;
  }
  fifo_[(fifo_head_ + fifo_size_) % reg::kFifoBytes] = byte;
  ++fifo_size_;
  return dropped;
}

std::uint8_t FakeMpu9150::pop_fifo_byte() noexcept {
  if (fifo_size_ == 0) return fifo_last_byte_;  // RM 4.31: the last byte again
  fifo_last_byte_ = fifo_[fifo_head_];
  fifo_head_ = (fifo_head_ + 1) % reg::kFifoBytes;
  --fifo_size_;
  return fifo_last_byte_;
}

void FakeMpu9150::clear_fifo() noexcept {
  fifo_head_ = 0;
  fifo_size_ = 0;
  fifo_count_latch_ = 0;
}

void FakeMpu9150::write_sample_registers(const RawImu& raw) noexcept {
  auto put = [this](std::uint8_t at, std::int16_t v) {
    const auto u = static_cast<std::uint16_t>(v);
    regs_[at] = static_cast<std::uint8_t>(u >> 8);
    regs_[at + 1] = static_cast<std::uint8_t>(u & 0xFF);
  };
  for (std::size_t i = 0; i < 3; ++i) {
    put(static_cast<std::uint8_t>(reg::kRegAccelXoutH + 2 * i), raw.accel[i]);
    put(static_cast<std::uint8_t>(reg::kRegGyroXoutH + 2 * i), raw.gyro[i]);
  }
  put(reg::kRegTempOutH, raw.temperature);
}

void FakeMpu9150::run_master(MonoNs t) noexcept {
  // Slaves 0-3 in order, then slave 4, one after the other on the auxiliary bus.
  const std::uint8_t dly = regs_[reg::kRegI2cSlv4Ctrl] & reg::kSlv4MstDlyMask;
  const bool delayed_due = (samples_taken_ % (1u + dly)) == 0;
  const std::uint8_t delay_ctrl = regs_[reg::kRegI2cMstDelayCtrl];
  MonoNs aux_t = t;
  std::size_t ext_offset = 0;
  for (int slave = 0; slave < 4; ++slave) {
    const bool due = (delay_ctrl & (1u << slave)) == 0 || delayed_due;
    run_slave(slave, due, aux_t, ext_offset);
  }
  if ((regs_[reg::kRegI2cSlv4Ctrl] & reg::kSlv4CtrlEn) != 0 &&
      ((delay_ctrl & reg::kSlv4DlyEn) == 0 || delayed_due)) {
    run_slave4(aux_t);
  }
}

void FakeMpu9150::run_slave(int slave, bool due, MonoNs& aux_t, std::size_t& ext_offset) noexcept {
  const auto base = static_cast<std::uint8_t>(reg::kRegI2cSlv0Addr + 3 * slave);
  const std::uint8_t addr = regs_[base];
  const std::uint8_t first = regs_[base + 1];
  const std::uint8_t ctrl = regs_[base + 2];
  const std::size_t length = ctrl & reg::kSlvCtrlLenMask;
  const bool read = (addr & reg::kSlvAddrRead) != 0;
  if ((ctrl & reg::kSlvCtrlEn) == 0 || length == 0) return;
  // EXT_SENS_DATA is allotted to enabled read slaves in slave order (RM 4.20).
  const std::size_t offset = ext_offset;
  if (read) ext_offset += length;
  if (!due) return;
  const bool present = options_.has_magnetometer && (addr & reg::kSlvAddrMask) == ak8975::kAddress;
  if (!present) {
    aux_t +=
        aux_bits_ns(i2c_timing::kStartBits + i2c_timing::kBitsPerByte + i2c_timing::trailer_bits());
    regs_[reg::kRegI2cMstStatus] |= static_cast<std::uint8_t>(1u << slave);  // I2C_SLVx_NACK
    return;
  }
  if (read) {
    std::array<std::uint8_t, 16> data{};
    ak_.read_block_at(aux_t, first, std::span<std::uint8_t>(data.data(), length));
    for (std::size_t i = 0; i < length && offset + i < 24; ++i) {
      regs_[reg::kRegExtSensData00 + offset + i] = data[i];
    }
    aux_t += aux_bits_ns(i2c_timing::read_block_bits(length));
  } else {
    ak_.write_at(aux_t, first, regs_[reg::kRegI2cSlv0Do + slave]);
    aux_t += aux_bits_ns(i2c_timing::write_byte_bits());
  }
}

void FakeMpu9150::run_slave4(MonoNs& aux_t) noexcept {
  const std::uint8_t addr = regs_[reg::kRegI2cSlv4Addr];
  const bool read = (addr & reg::kSlvAddrRead) != 0;
  const bool present = options_.has_magnetometer && (addr & reg::kSlvAddrMask) == ak8975::kAddress;
  std::uint8_t status = reg::kMstStatusSlv4Done;
  if (!present) {
    status |= reg::kMstStatusSlv4Nack;
  } else if (read) {
    regs_[reg::kRegI2cSlv4Di] = ak_.read_at(aux_t, regs_[reg::kRegI2cSlv4Reg]);
    aux_t += aux_bits_ns(i2c_timing::read_byte_bits());
  } else {
    ak_.write_at(aux_t, regs_[reg::kRegI2cSlv4Reg], regs_[reg::kRegI2cSlv4Do]);
    aux_t += aux_bits_ns(i2c_timing::write_byte_bits());
  }
  regs_[reg::kRegI2cMstStatus] |= status;
  // I2C_SLV4_EN clears after one transfer (RM 4.12).
  regs_[reg::kRegI2cSlv4Ctrl] =
      static_cast<std::uint8_t>(regs_[reg::kRegI2cSlv4Ctrl] & ~reg::kSlv4CtrlEn);
  if ((regs_[reg::kRegI2cSlv4Ctrl] & reg::kSlv4CtrlIntEn) != 0 &&
      (regs_[reg::kRegIntEnable] & reg::kIntI2cMst) != 0) {
    regs_[reg::kRegIntStatus] |= reg::kIntI2cMst;
  }
}

// ------------------------------------------------------------- bus hooks

bool FakeMpu9150::acknowledge_address() noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  return !(resetting_ && options_.nack_while_resetting);
}

std::uint8_t FakeMpu9150::read_locked(std::uint8_t r) noexcept {
  if (resetting_) return 0x00;
  r &= 0x7F;
  std::uint8_t value = regs_[r];
  if (r == reg::kRegFifoCountH) {
    fifo_count_latch_ = static_cast<std::uint16_t>(fifo_size_);  // RM 4.30
    value = static_cast<std::uint8_t>(fifo_count_latch_ >> 8);
  } else if (r == reg::kRegFifoCountL) {
    value = static_cast<std::uint8_t>(fifo_count_latch_ & 0xFF);
  } else if (r == reg::kRegFifoRw) {
    value = pop_fifo_byte();
  }
  if (r == reg::kRegIntStatus || (regs_[reg::kRegIntPinCfg] & reg::kIntPinCfgIntRdClear) != 0) {
    regs_[reg::kRegIntStatus] = 0;  // RM 4.16, 4.14 INT_RD_CLEAR
  }
  if (r == reg::kRegI2cMstStatus) regs_[reg::kRegI2cMstStatus] = 0;  // RM 4.13
  return value;
}

bool FakeMpu9150::write_locked(std::uint8_t r, std::uint8_t value) noexcept {
  if (resetting_) return true;  // zeros mode: acknowledged, ignored
  if (!reg::is_writable(r)) return true;
  const MonoNs now = clock_.now();
  switch (r) {
    case reg::kRegPwrMgmt1:
      if ((value & reg::kPwrMgmt1DeviceReset) != 0) {
        ++device_resets_;
        load_reset_values();
        regs_[reg::kRegPwrMgmt1] |= reg::kPwrMgmt1DeviceReset;
        resetting_ = true;
        reset_done_ns_ = now + options_.reset_duration_ns;
        period_ns_ = 0.0;
        return true;
      }
      regs_[r] = value;
      reanchor(now);
      return true;
    case reg::kRegSmplrtDiv:
    case reg::kRegConfig: {
      const bool rate_changed = r == reg::kRegSmplrtDiv
                                    ? regs_[r] != value
                                    : ((regs_[r] ^ value) & reg::kConfigDlpfMask) != 0;
      regs_[r] = value;
      if (rate_changed) reanchor(now);
      return true;
    }
    case reg::kRegFifoRw: push_fifo_byte(value); return true;
    case reg::kRegUserCtrl:
      if ((value & reg::kUserCtrlFifoReset) != 0) clear_fifo();
      if ((value & reg::kUserCtrlSigCondReset) != 0) {
        for (std::uint8_t i = reg::kRegAccelXoutH; i <= reg::kRegGyroZoutL; ++i) regs_[i] = 0;
      }
      regs_[r] =
          static_cast<std::uint8_t>(value & ~(reg::kUserCtrlFifoReset | reg::kUserCtrlI2cMstReset |
                                              reg::kUserCtrlSigCondReset));
      return true;
    case reg::kRegSignalPathReset:
      if (value != 0) {
        for (std::uint8_t i = reg::kRegAccelXoutH; i <= reg::kRegGyroZoutL; ++i) regs_[i] = 0;
      }
      regs_[r] = 0;  // self-clearing
      return true;
    default: regs_[r] = value; return true;
  }
}

bool FakeMpu9150::write_register(std::uint8_t r, std::uint8_t value) noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  return write_locked(r, value);
}

std::uint8_t FakeMpu9150::read_register(std::uint8_t r) noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  return read_locked(r);
}

void FakeMpu9150::read_registers(std::uint8_t first, std::span<std::uint8_t> out) noexcept {
  // One instant for the whole burst: the chip's shadow registers make a burst
  // read coherent (RM 4.17-4.19).
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  std::uint8_t r = first;
  for (auto& byte : out) {
    byte = read_locked(r);
    if (r != reg::kRegFifoRw) ++r;  // a burst from FIFO_R_W keeps popping the FIFO
  }
}

FakeI2cDevice* FakeMpu9150::pass_through(std::uint8_t address) noexcept {
  std::lock_guard lock(mutex_);
  if (address != ak8975::kAddress || !options_.has_magnetometer || resetting_) return nullptr;
  const bool bypass = (regs_[reg::kRegIntPinCfg] & reg::kIntPinCfgI2cBypassEn) != 0;
  const bool master = (regs_[reg::kRegUserCtrl] & reg::kUserCtrlI2cMstEn) != 0;
  // RM 4.14: with I2C_BYPASS_EN and the master off, the host reaches the auxiliary bus.
  return bypass && !master ? &ak_ : nullptr;
}

void FakeMpu9150::power_on_reset() noexcept {
  brown_out();
}

// ------------------------------------------------------------ pins, knobs

void FakeMpu9150::drive_fsync(const PwmWaveform& wave) noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  fsync_wave_ = wave;
}

void FakeMpu9150::set_fsync_level(bool level) noexcept {
  std::lock_guard lock(mutex_);
  if (fsync_wave_) return;
  advance_to(clock_.now());
  if (level == fsync_pin_ && !ignoring_strobe_) return;
  if (level) {
    if (ignoring_strobe_) return;
    if (strobes_to_miss_ > 0) {
      --strobes_to_miss_;
      ignoring_strobe_ = true;  // this chip never sees the pulse
      return;
    }
    fsync_latch_ = true;
    fsync_pin_ = true;
  } else {
    ignoring_strobe_ = false;
    fsync_pin_ = false;
  }
}

void FakeMpu9150::brown_out() noexcept {
  std::lock_guard lock(mutex_);
  resetting_ = false;
  load_reset_values();
  ak_.power_on_reset();
  reanchor(clock_.now());
}

void FakeMpu9150::set_stuck_output(bool stuck) noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  stuck_ = stuck;
}

void FakeMpu9150::miss_strobes(std::uint32_t strobes) noexcept {
  std::lock_guard lock(mutex_);
  strobes_to_miss_ = strobes;
}

void FakeMpu9150::set_source(ImuSignalSource* source) noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  source_ = source;
}

void FakeMpu9150::set_magnetic_field(const Vec3& field_ut) noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  ak_.set_field(field_ut);
}

std::uint8_t FakeMpu9150::peek_register(std::uint8_t r) noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  return regs_[r & 0x7F];
}

std::uint64_t FakeMpu9150::samples_taken() noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  return samples_taken_;
}

MonoNs FakeMpu9150::last_sample_ns() noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  return last_sample_ns_;
}

double FakeMpu9150::sample_period_ns() noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  return period_ns_;
}

bool FakeMpu9150::resetting() noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  return resetting_;
}

std::size_t FakeMpu9150::fifo_bytes() noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  return fifo_size_;
}

std::uint64_t FakeMpu9150::fifo_overflows() noexcept {
  std::lock_guard lock(mutex_);
  advance_to(clock_.now());
  return fifo_overflows_;
}

std::uint64_t FakeMpu9150::device_resets() const noexcept {
  std::lock_guard lock(mutex_);
  return device_resets_;
}

}  // namespace omega
