#include "mpu9150/mpu9150.hpp"

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>

#include "mpu9150/ak8975_registers.hpp"

namespace omega {

namespace reg = mpu9150;

namespace {

// A failed configuration step is retried this often before the whole
// sequence starts again from DEVICE_RESET.
constexpr std::uint32_t kStepRetries = 3;
constexpr MonoNs kStepRetryDelayNs = 1'000'000;
// After DEVICE_RESET a chip may still be busy; WHO_AM_I is tried this often.
constexpr std::uint32_t kIdentifyRetries = 10;
constexpr MonoNs kIdentifyRetryDelayNs = 10'000'000;
// Failed recoveries wait before the next try, doubling up to a ceiling, so a
// chip that is gone does not keep the bus busy.
constexpr MonoNs kFirstBackoffNs = 10'000'000;
constexpr MonoNs kMaxBackoffNs = 1'000'000'000;
// Slave-4 transfers complete at the chip's next sample; poll this long.
constexpr MonoNs kSlave4TimeoutNs = 50'000'000;

std::int16_t be16(const std::uint8_t* p) noexcept {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>((p[0] << 8) | p[1]));
}
std::int16_t le16(const std::uint8_t* p) noexcept {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>((p[1] << 8) | p[0]));
}

const char* who_am_i_hint(std::uint8_t value) noexcept {
  switch (value) {
    case reg::kWhoAmIMpu6500: return " (0x70 is an MPU-6500, which has a different register map)";
    case reg::kWhoAmIMpu9250:
      return " (0x71 is an MPU-9250, which has a different register map and an AK8963)";
    case reg::kWhoAmIMpu9255: return " (0x73 is an MPU-9255, which this driver does not support)";
    case 0x00:
    case 0xFF: return " (all zeros or ones: SDA floating or shorted, check the pull-ups)";
    default: return "";
  }
}

}  // namespace

Mpu9150::Mpu9150(I2cBus& bus, Clock& clock, Mpu9150Config config)
    : bus_(bus),
      clock_(clock),
      config_(config),
      bus_name_(bus.name()),
      plan_(plan_configuration(config)) {}

void Mpu9150::set_last_error(const char* format, ...) noexcept {
  va_list args;
  va_start(args, format);
  std::vsnprintf(last_error_.data(), last_error_.size(), format, args);
  va_end(args);
}

Mpu9150Error Mpu9150::describe_transfer_failure(I2cStatus status, const char* doing) noexcept {
  const unsigned a = config_.address;
  const char* bus = bus_name_.c_str();
  switch (status) {
    case I2cStatus::kNack:
      // The bus number for the i2cdetect hint, if the name is /dev/i2c-N.
      if (const char* dash = std::strrchr(bus, '-');
          dash != nullptr && std::strncmp(bus, "/dev/i2c-", 9) == 0) {
        set_last_error(
            "no device at 0x%02X on %s (NACK) while %s: check AD0 is tied %s%s and the wiring "
            "(SDA, SCL, 3.3 V, GND); 'i2cdetect -y %s' lists the addresses that answer",
            a, bus, doing, a == reg::kAddressAd0High ? "high" : "low",
            a == reg::kAddressAd0High ? " on the second board" : "", dash + 1);
      } else {
        set_last_error(
            "no device at 0x%02X on %s (NACK) while %s: check AD0 is tied %s%s and the wiring "
            "(SDA, SCL, 3.3 V, GND)",
            a, bus, doing, a == reg::kAddressAd0High ? "high" : "low",
            a == reg::kAddressAd0High ? " on the second board" : "");
      }
      return Mpu9150Error::kNoDevice;
    case I2cStatus::kTimeout:
      set_last_error(
          "I2C timeout at 0x%02X on %s while %s: SDA or SCL held low or missing pull-ups; check "
          "the wiring, and power-cycle the sensors if a chip is stuck mid-transfer",
          a, bus, doing);
      return Mpu9150Error::kBusError;
    case I2cStatus::kUnsupported:
      set_last_error("the adapter of %s cannot do the transfer needed while %s (0x%02X)", bus,
                     doing, a);
      return Mpu9150Error::kBusError;
    case I2cStatus::kInvalidArgument:
      set_last_error("invalid I2C request to 0x%02X on %s while %s", a, bus, doing);
      return Mpu9150Error::kBusError;
    case I2cStatus::kOk:
    case I2cStatus::kBusError: break;
  }
  set_last_error(
      "I2C bus error at 0x%02X on %s while %s: check the wiring and pull-ups; if the address is "
      "busy, a kernel driver (an inv-mpu6050 device-tree overlay) may own it",
      a, bus, doing);
  return Mpu9150Error::kBusError;
}

void Mpu9150::enter(Mpu9150State state, MonoNs deadline) noexcept {
  state_ = state;
  deadline_ = deadline;
  step_failures_ = 0;
}

// ---------------------------------------------------------------- bring-up

BringUpResult Mpu9150::bring_up() {
  BringUpResult result;
  if (std::string problem = validate(config_); !problem.empty()) {
    state_ = Mpu9150State::kFailed;
    result.error = Mpu9150Error::kInvalidConfig;
    char where[96];
    std::snprintf(where, sizeof where, "MPU-9150 at 0x%02X on %s: ", config_.address,
                  bus_name_.c_str());
    result.message = where + problem;
    std::snprintf(last_error_.data(), last_error_.size(), "%s", result.message.c_str());
    return result;
  }
  bringing_up_ = true;
  recovering_ = false;
  report_recovered_ = false;
  Mpu9150Error error = Mpu9150Error::kNone;
  for (std::uint32_t attempt = 0; attempt < config_.bring_up_attempts; ++attempt) {
    enter(Mpu9150State::kReset);
    error = Mpu9150Error::kNone;
    while (state_ != Mpu9150State::kRunning) {
      if (state_ == Mpu9150State::kMagnetometer) {
        // Blocking, so only here: it waits for the chip's own I2C master.
        error = identify_magnetometer();
        if (error != Mpu9150Error::kNone) break;
        const std::size_t resume_at = step_index_;
        enter(Mpu9150State::kConfigure);
        step_index_ = resume_at;
        continue;
      }
      const StepResult r = step();
      if (r == StepResult::kWait) {
        clock_.sleep_until(deadline_);
      } else if (r == StepResult::kFailed) {
        error = pending_error_;
        break;
      }
    }
    if (state_ == Mpu9150State::kRunning) break;
    // A wrong chip or magnetometer will not change on a second try.
    if (error == Mpu9150Error::kWrongChip || error == Mpu9150Error::kWrongMagnetometer ||
        error == Mpu9150Error::kNoMagnetometer) {
      break;
    }
  }
  bringing_up_ = false;
  result.who_am_i = last_who_am_i_;
  if (state_ == Mpu9150State::kRunning) {
    last_error_[0] = '\0';
    report_recovered_ = false;
    return result;
  }
  state_ = Mpu9150State::kFailed;
  result.error = error == Mpu9150Error::kNone ? Mpu9150Error::kBusError : error;
  result.message = last_error_.data();
  return result;
}

Mpu9150::StepResult Mpu9150::step() noexcept {
  if (deadline_ != 0 && clock_.now() < deadline_) return StepResult::kWait;
  deadline_ = 0;
  switch (state_) {
    case Mpu9150State::kReset: return step_reset();
    case Mpu9150State::kResetWait: enter(Mpu9150State::kIdentify); return StepResult::kProgress;
    case Mpu9150State::kIdentify: return step_identify();
    case Mpu9150State::kConfigure: return step_configure();
    case Mpu9150State::kVerify: return step_verify();
    case Mpu9150State::kStartup:
      // FIFO mode: what the chip queued while starting up goes; the stream
      // begins now.
      if (config_.fifo) {
        if (const I2cStatus s = restart_fifo(); s != I2cStatus::kOk) {
          ++counters_.bad_transfers;
          return step_failed(describe_transfer_failure(s, "resetting the FIFO"), kStepRetryDelayNs);
        }
      }
      enter(Mpu9150State::kRunning);
      consecutive_failures_ = 0;
      have_previous_block_ = false;
      repeats_ = 0;
      backoff_ns_ = 0;
      if (recovering_) {
        recovering_ = false;
        report_recovered_ = true;
        ++counters_.recoveries;
      }
      return StepResult::kProgress;
    case Mpu9150State::kBackoff: enter(Mpu9150State::kReset); return StepResult::kProgress;
    case Mpu9150State::kMagnetometer:  // handled by bring_up()
    case Mpu9150State::kOff:
    case Mpu9150State::kRunning:
    case Mpu9150State::kFailed:
    case Mpu9150State::kAsleep: return StepResult::kProgress;
  }
  return StepResult::kProgress;
}

Mpu9150::StepResult Mpu9150::step_failed(Mpu9150Error error, MonoNs retry_delay_ns) noexcept {
  pending_error_ = error;
  const std::uint32_t retries = state_ == Mpu9150State::kIdentify ? kIdentifyRetries : kStepRetries;
  if (error != Mpu9150Error::kWrongChip && ++step_failures_ < retries) {
    deadline_ = clock_.now() + retry_delay_ns;  // same state, try again
    return StepResult::kWait;
  }
  if (bringing_up_) return StepResult::kFailed;
  // Recovery inside service(): wait, then start again from DEVICE_RESET.
  backoff_ns_ = backoff_ns_ == 0 ? kFirstBackoffNs : std::min(2 * backoff_ns_, kMaxBackoffNs);
  enter(Mpu9150State::kBackoff, clock_.now() + backoff_ns_);
  return StepResult::kFailed;
}

Mpu9150::StepResult Mpu9150::step_reset() noexcept {
  const I2cStatus s =
      bus_.write_byte(config_.address, reg::kRegPwrMgmt1, reg::kPwrMgmt1DeviceReset);
  if (s != I2cStatus::kOk) {
    ++counters_.bad_transfers;
    return step_failed(describe_transfer_failure(s, "writing DEVICE_RESET"), kStepRetryDelayNs);
  }
  ++counters_.resets;
  // All registers return to their reset values: the magnetometer read shape
  // and the data-ready comparison start afresh.
  have_previous_block_ = false;
  repeats_ = 0;
  enter(Mpu9150State::kResetWait, clock_.now() + reg::kResetDelayNs);
  return StepResult::kWait;
}

Mpu9150::StepResult Mpu9150::step_identify() noexcept {
  std::uint8_t who = 0;
  const I2cStatus s = bus_.read_byte(config_.address, reg::kRegWhoAmI, who);
  if (s != I2cStatus::kOk) {
    ++counters_.bad_transfers;
    const Mpu9150Error e = describe_transfer_failure(s, "reading WHO_AM_I after DEVICE_RESET");
    if (step_failures_ + 1 >= kIdentifyRetries && e == Mpu9150Error::kNoDevice) {
      set_last_error(
          "0x%02X on %s did not answer again within %lld ms of DEVICE_RESET (NACK): the chip may "
          "be losing power; check its supply and wiring",
          config_.address, bus_name_.c_str(),
          static_cast<long long>((reg::kResetDelayNs + kIdentifyRetries * kIdentifyRetryDelayNs) /
                                 1'000'000));
      return step_failed(Mpu9150Error::kResetTimeout, kIdentifyRetryDelayNs);
    }
    return step_failed(e, kIdentifyRetryDelayNs);
  }
  last_who_am_i_ = who;
  if (who == 0x00 && step_failures_ + 1 < kIdentifyRetries) {
    // Some parts answer zeros rather than NACK while the reset completes.
    ++step_failures_;
    deadline_ = clock_.now() + kIdentifyRetryDelayNs;
    return StepResult::kWait;
  }
  if (who != reg::kWhoAmIValue) {
    set_last_error("WHO_AM_I 0x%02X at 0x%02X on %s: not an MPU-9150/6050, which reads 0x68%s", who,
                   config_.address, bus_name_.c_str(), who_am_i_hint(who));
    return step_failed(Mpu9150Error::kWrongChip, kStepRetryDelayNs);
  }
  enter(Mpu9150State::kConfigure);
  step_index_ = 0;
  return StepResult::kProgress;
}

Mpu9150::StepResult Mpu9150::step_configure() noexcept {
  if (config_.magnetometer && !magnetometer_known_ &&
      step_index_ == plan_.magnetometer_identify_at) {
    if (!bringing_up_) {
      // Cannot happen after a successful bring-up; be safe rather than block.
      set_last_error("magnetometer of 0x%02X on %s was never identified", config_.address,
                     bus_name_.c_str());
      return step_failed(Mpu9150Error::kNoMagnetometer, kStepRetryDelayNs);
    }
    enter(Mpu9150State::kMagnetometer);
    return StepResult::kProgress;
  }
  if (step_index_ >= plan_.write_count) {
    enter(Mpu9150State::kVerify);
    step_index_ = 0;
    return StepResult::kProgress;
  }
  const RegisterWrite& w = plan_.writes[step_index_];
  const I2cStatus s = bus_.write_byte(config_.address, w.reg, w.value);
  if (s != I2cStatus::kOk) {
    ++counters_.bad_transfers;
    return step_failed(describe_transfer_failure(s, "writing the configuration"),
                       kStepRetryDelayNs);
  }
  step_failures_ = 0;
  ++step_index_;
  return StepResult::kProgress;
}

Mpu9150::StepResult Mpu9150::step_verify() noexcept {
  if (step_index_ >= plan_.check_count) {
    // The gyro needs its start-up time before its output (and the PLL clock
    // derived from it) can be trusted.
    enter(Mpu9150State::kStartup, clock_.now() + reg::kGyroStartupNs);
    return StepResult::kWait;
  }
  const RegisterCheck& c = plan_.checks[step_index_];
  std::uint8_t value = 0;
  const I2cStatus s = bus_.read_byte(config_.address, c.reg, value);
  if (s != I2cStatus::kOk) {
    ++counters_.bad_transfers;
    return step_failed(describe_transfer_failure(s, "verifying the configuration"),
                       kStepRetryDelayNs);
  }
  if (!c.matches(value)) {
    set_last_error(
        "%s (0x%02X) at 0x%02X on %s reads 0x%02X after configuration (bits 0x%02X must be set, "
        "0x%02X clear): the chip is not keeping its configuration; another master on the bus, or "
        "a failing part",
        mpu9150_register_name(c.reg).data(), c.reg, config_.address, bus_name_.c_str(), value,
        c.set_bits, c.clear_bits);
    return step_failed(Mpu9150Error::kVerifyFailed, kStepRetryDelayNs);
  }
  step_failures_ = 0;
  ++step_index_;
  return StepResult::kProgress;
}

// ----------------------------------------------------- magnetometer set-up

Mpu9150Error Mpu9150::slave4_transfer(bool read, std::uint8_t ak_reg, std::uint8_t out_value,
                                      std::uint8_t& in_value) noexcept {
  const std::uint8_t a = config_.address;
  const std::uint8_t slave_addr =
      static_cast<std::uint8_t>(ak8975::kAddress | (read ? reg::kSlvAddrRead : 0));
  const RegisterWrite setup[] = {
      {reg::kRegI2cSlv4Addr, slave_addr},
      {reg::kRegI2cSlv4Reg, ak_reg},
      {reg::kRegI2cSlv4Do, out_value},
      {reg::kRegI2cSlv4Ctrl, reg::kSlv4CtrlEn},  // I2C_MST_DLY 0 while setting up
  };
  for (const RegisterWrite& w : setup) {
    if (!read || w.reg != reg::kRegI2cSlv4Do) {
      const I2cStatus s = bus_.write_byte(a, w.reg, w.value);
      if (s != I2cStatus::kOk) {
        ++counters_.bad_transfers;
        return describe_transfer_failure(s, "programming I2C slave 4 for the AK8975");
      }
    }
  }
  // The transfer runs at the chip's next sample: poll once per sample period.
  const MonoNs period = static_cast<MonoNs>(1e9 / sample_rate_hz(config_));
  const MonoNs give_up = clock_.now() + kSlave4TimeoutNs;
  std::uint8_t status = 0;
  for (;;) {
    clock_.sleep_for(std::max<MonoNs>(period, 100'000));
    const I2cStatus s = bus_.read_byte(a, reg::kRegI2cMstStatus, status);
    if (s != I2cStatus::kOk) {
      ++counters_.bad_transfers;
      return describe_transfer_failure(s, "waiting for I2C slave 4");
    }
    if ((status & (reg::kMstStatusSlv4Done | reg::kMstStatusSlv4Nack)) != 0) break;
    if (clock_.now() >= give_up) {
      set_last_error(
          "the I2C master of 0x%02X on %s did not complete a transfer to the AK8975 within %lld "
          "ms (I2C_MST_STATUS 0x%02X): the chip's sample clock is not running",
          a, bus_name_.c_str(), static_cast<long long>(kSlave4TimeoutNs / 1'000'000), status);
      return Mpu9150Error::kNoMagnetometer;
    }
  }
  if ((status & reg::kMstStatusSlv4Nack) != 0) {
    set_last_error(
        "no AK8975 answered at 0x0C on the auxiliary bus of 0x%02X on %s (I2C_MST_STATUS 0x%02X): "
        "an MPU-6050 has no magnetometer; set magnetometer = false, or check that nothing holds "
        "the auxiliary bus (AUX_DA/AUX_CL)",
        a, bus_name_.c_str(), status);
    return Mpu9150Error::kNoMagnetometer;
  }
  if (read) {
    const I2cStatus s = bus_.read_byte(a, reg::kRegI2cSlv4Di, in_value);
    if (s != I2cStatus::kOk) {
      ++counters_.bad_transfers;
      return describe_transfer_failure(s, "reading I2C_SLV4_DI");
    }
  }
  return Mpu9150Error::kNone;
}

Mpu9150Error Mpu9150::identify_magnetometer() noexcept {
  std::uint8_t wia = 0;
  std::uint8_t unused = 0;
  if (const Mpu9150Error e = slave4_transfer(true, ak8975::kRegWia, 0, wia);
      e != Mpu9150Error::kNone) {
    return e;
  }
  if (wia != ak8975::kWiaValue) {
    set_last_error(
        "AK8975 WIA 0x%02X behind 0x%02X on %s: expected 0x48; the part at 0x0C on the "
        "auxiliary bus is not the MPU-9150's magnetometer",
        wia, config_.address, bus_name_.c_str());
    return Mpu9150Error::kWrongMagnetometer;
  }
  // Fuse ROM access needs power-down first, and 100 us between modes (AK 6.3).
  const std::uint8_t modes[] = {ak8975::kModePowerDown, ak8975::kModeFuseRom};
  for (const std::uint8_t mode : modes) {
    if (const Mpu9150Error e = slave4_transfer(false, ak8975::kRegCntl, mode, unused);
        e != Mpu9150Error::kNone) {
      return e;
    }
    clock_.sleep_for(ak8975::kModeChangeDelayNs);
  }
  for (std::size_t i = 0; i < 3; ++i) {
    std::uint8_t asa = 0;
    if (const Mpu9150Error e =
            slave4_transfer(true, static_cast<std::uint8_t>(ak8975::kRegAsax + i), 0, asa);
        e != Mpu9150Error::kNone) {
      return e;
    }
    asa_[i] = asa;
    asa_scale_[i] = ak8975::sensitivity_adjustment(asa);
  }
  if (const Mpu9150Error e =
          slave4_transfer(false, ak8975::kRegCntl, ak8975::kModePowerDown, unused);
      e != Mpu9150Error::kNone) {
    return e;
  }
  clock_.sleep_for(ak8975::kModeChangeDelayNs);
  magnetometer_known_ = true;
  return Mpu9150Error::kNone;
}

// ---------------------------------------------------------------- sampling

void Mpu9150::note_failed_transfer(I2cStatus status) noexcept {
  ++counters_.bad_transfers;
  if (++consecutive_failures_ >= config_.failed_transfers_before_reset) {
    describe_transfer_failure(status, "sampling");
    begin_recovery();
  }
}

void Mpu9150::begin_recovery() noexcept {
  recovering_ = true;
  fifo_counted_left_ = 0;
  report_recovered_ = false;
  consecutive_failures_ = 0;
  next_check_ = 0;
  enter(Mpu9150State::kReset);
}

SensorReadStatus Mpu9150::read(SensorRead& out) noexcept {
  if (state_ != Mpu9150State::kRunning) return SensorReadStatus::kNotReady;
  const std::span<std::uint8_t> block(block_.data(), plan_.block_length);
  const I2cStatus s = bus_.read_block(config_.address, plan_.block_first, block);
  out.done_ns = clock_.now();
  if (s != I2cStatus::kOk) {
    note_failed_transfer(s);
    return SensorReadStatus::kFailed;
  }
  consecutive_failures_ = 0;
  const bool data_ready = !config_.data_ready_check || (block[0] & reg::kIntDataRdy) != 0;
  parse_block(block, out);  // also clears the FSYNC latch, which is no sample data
  const bool frozen = frozen_after(block);
  if (!data_ready) ++counters_.data_ready_misses;
  if (!data_ready || frozen) return SensorReadStatus::kStale;
  ++counters_.reads;
  if (report_recovered_) {
    report_recovered_ = false;
    return SensorReadStatus::kRecovered;
  }
  return SensorReadStatus::kOk;
}

bool Mpu9150::frozen_after(std::span<const std::uint8_t> block) noexcept {
  // Without DATA_RDY a repeat of the previous block bit for bit is a sample
  // already seen (noise makes two real samples differ), whether read from
  // the data registers or from the FIFO. The FSYNC latch bit, cleared by
  // parse_block(), is left out: a stuck chip may still latch strobes.
  const bool fits = block.size() <= previous_block_.size();  // 22 bytes at most
  const bool repeated = fits && !config_.data_ready_check && have_previous_block_ &&
                        std::equal(block.begin(), block.end(), previous_block_.begin());
  if (fits) std::copy(block.begin(), block.end(), previous_block_.begin());
  have_previous_block_ = fits;
  repeats_ = repeated ? repeats_ + 1 : 0;
  if (repeated) ++counters_.data_ready_misses;
  return config_.repeats_before_stale != 0 && repeats_ >= config_.repeats_before_stale;
}

void Mpu9150::parse_block(std::span<std::uint8_t> block, SensorRead& out) noexcept {
  out.fsync_tag = 0;
  if (const std::uint8_t fsync_reg =
          reg::fsync_latch_register(static_cast<std::uint8_t>(config_.fsync_channel));
      fsync_reg != 0) {
    const std::size_t at = static_cast<std::size_t>(fsync_reg - plan_.block_first);
    if (at < block.size()) {
      out.fsync_tag = block[at] & 0x01;
      block[at] = static_cast<std::uint8_t>(block[at] & 0xFE);  // the latch is not data
    }
  }
  const std::uint8_t* p = block.data() + plan_.accel_offset;
  for (std::size_t i = 0; i < 3; ++i) out.raw.accel[i] = be16(p + 2 * i);
  out.raw.temperature = be16(p + 6);
  const bool have_gyro = plan_.block_length - plan_.accel_offset >= reg::kSampleBlockBytes;
  for (std::size_t i = 0; i < 3; ++i) out.raw.gyro[i] = have_gyro ? be16(p + 8 + 2 * i) : 0;
  out.si = to_si(out.raw, config_.accel_range, config_.gyro_range);
  // A tagged channel's bit 0 is gone, so positive full scale reads 32766.
  const std::size_t channel = static_cast<std::size_t>(config_.fsync_channel);
  if (channel >= static_cast<std::size_t>(FsyncChannel::kAccelXoutL)) {
    const std::size_t axis = channel - static_cast<std::size_t>(FsyncChannel::kAccelXoutL);
    out.si.accel_saturated = out.si.accel_saturated || out.raw.accel[axis] == 32766;
  } else if (channel >= static_cast<std::size_t>(FsyncChannel::kGyroXoutL)) {
    const std::size_t axis = channel - static_cast<std::size_t>(FsyncChannel::kGyroXoutL);
    out.si.gyro_saturated = out.si.gyro_saturated || out.raw.gyro[axis] == 32766;
  }
  if (config_.magnetometer) {
    parse_magnetometer(
        block.subspan(plan_.accel_offset + reg::kSampleBlockBytes, ak8975::kDataBlockBytes));
  }
}

void Mpu9150::parse_magnetometer(std::span<const std::uint8_t> d) noexcept {
  // Slave 0 copies ST1..ST2 at every sample and its ST2 read clears DRDY, so a
  // measurement shows DRDY in one sample's copy. Reading faster than the chip
  // samples sees that copy twice: only DRDY after no DRDY, or changed bytes, is new.
  const bool drdy = (d[0] & ak8975::kSt1Drdy) != 0;
  const bool previous_drdy = (previous_mag_[0] & ak8975::kSt1Drdy) != 0;
  const bool changed = !std::equal(d.begin(), d.end(), previous_mag_.begin());
  std::copy(d.begin(), d.end(), previous_mag_.begin());
  mag_.fresh = drdy && (!previous_drdy || changed);
  if (!mag_.fresh) return;
  ++counters_.mag_samples;
  const std::uint8_t st2 = d[7];
  mag_.valid = (st2 & (ak8975::kSt2Hofl | ak8975::kSt2Derr)) == 0;
  if (!mag_.valid) ++counters_.mag_invalid;
  for (std::size_t i = 0; i < 3; ++i) {
    mag_.raw[i] = le16(d.data() + 1 + 2 * i);
    mag_.field_ut[static_cast<Eigen::Index>(i)] =
        mag_.raw[i] * ak8975::kMicroteslaPerLsb * asa_scale_[i];
  }
}

// ------------------------------------------------------------------ health

void Mpu9150::service() noexcept {
  switch (state_) {
    case Mpu9150State::kRunning: check_one_register(); return;
    case Mpu9150State::kOff:
    case Mpu9150State::kFailed:
    case Mpu9150State::kAsleep:
    case Mpu9150State::kMagnetometer: return;
    default: step(); return;  // one bounded recovery step
  }
}

void Mpu9150::check_one_register() noexcept {
  if (plan_.check_count == 0) return;
  const RegisterCheck& c = plan_.checks[next_check_];
  next_check_ = (next_check_ + 1) % plan_.check_count;
  std::uint8_t value = 0;
  const I2cStatus s = bus_.read_byte(config_.address, c.reg, value);
  if (s != I2cStatus::kOk) {
    note_failed_transfer(s);
    return;
  }
  consecutive_failures_ = 0;
  ++counters_.register_checks;
  if (c.matches(value)) return;
  ++counters_.bad_registers;
  set_last_error(
      "%s (0x%02X) at 0x%02X on %s reads 0x%02X (bits 0x%02X must be set, 0x%02X clear): the "
      "chip lost its configuration (a brown-out or reset); resetting and reconfiguring it",
      mpu9150_register_name(c.reg).data(), c.reg, config_.address, bus_name_.c_str(), value,
      c.set_bits, c.clear_bits);
  begin_recovery();
}

void Mpu9150::put_to_sleep() noexcept {
  const std::uint8_t a = config_.address;
  auto write = [&](std::uint8_t r, std::uint8_t v) {
    if (bus_.write_byte(a, r, v) != I2cStatus::kOk) ++counters_.bad_transfers;
  };
  if (config_.magnetometer) {
    // Stop re-triggering the AK8975 first; it then stays in power-down.
    write(reg::kRegI2cSlv1Ctrl, 0x00);
    write(reg::kRegI2cSlv0Ctrl, 0x00);
  }
  if (config_.magnetometer || config_.fifo) write(reg::kRegUserCtrl, 0x00);
  write(reg::kRegPwrMgmt1,
        static_cast<std::uint8_t>(reg::kPwrMgmt1Sleep |
                                  static_cast<std::uint8_t>(config_.clock_source)));
  enter(Mpu9150State::kAsleep);
}

}  // namespace omega
