// Driver for one InvenSense MPU-9150 (and its AK8975 magnetometer) on an I2cBus.
//
// Life cycle: construct, bring_up() once (blocking, bounded: about 200 ms on
// success), then per cycle read() and service(). service() re-checks one
// configuration register per call, and when a check fails (the chip was reset
// by a brown-out) or transfers keep failing, it walks the chip back through
// reset and configuration in bounded steps: it never blocks for the 100 ms
// reset wait, which is a state with a deadline. put_to_sleep() at shutdown.
//
// The magnetometer is read through the MPU-9150's own I2C master: I2C bypass
// is never enabled, so two chips on one bus never expose two AK8975s at 0x0C.
// Single thread: read(), service() and put_to_sleep() from one thread.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "acquisition/sensor.hpp"
#include "clock/clock.hpp"
#include "i2c/i2c_bus.hpp"
#include "mpu9150/mpu9150_registers.hpp"
#include "omega/names.hpp"
#include "omega/types.hpp"
#include "omega/units.hpp"

namespace omega {

/// PWR_MGMT_1 CLKSEL (RM 4.28); the enumerator is the register code.
enum class ClockSource : std::uint8_t {
  kInternal8MHz = 0,
  kPllGyroX = 1,  ///< recommended, the default
  kPllGyroY = 2,
  kPllGyroZ = 3,
  kPllExternal32kHz = 4,  ///< 32.768 kHz on CLKIN: share one crystal and both chips' rates agree
  kPllExternal19MHz = 5,  ///< 19.2 MHz on CLKIN
};

/// CONFIG EXT_SYNC_SET (RM 4.3): which register's bit 0 carries the FSYNC latch.
enum class FsyncChannel : std::uint8_t {
  kDisabled = 0,
  kTempOutL = 1,  ///< the default: costs 1/340 degC of temperature resolution, nothing useful
  kGyroXoutL = 2,
  kGyroYoutL = 3,
  kGyroZoutL = 4,
  kAccelXoutL = 5,
  kAccelYoutL = 6,
  kAccelZoutL = 7,
};

/// The names configurations and logs give each CLKSEL and EXT_SYNC_SET
/// value: the only spelling of each, in both directions.
inline constexpr std::array<NamedValue<ClockSource>, 6> kClockSourceNames{{
    {ClockSource::kInternal8MHz, "internal"},
    {ClockSource::kPllGyroX, "pll-gyro-x"},
    {ClockSource::kPllGyroY, "pll-gyro-y"},
    {ClockSource::kPllGyroZ, "pll-gyro-z"},
    {ClockSource::kPllExternal32kHz, "external-32k"},
    {ClockSource::kPllExternal19MHz, "external-19m2"},
}};
inline constexpr std::array<NamedValue<FsyncChannel>, 8> kFsyncChannelNames{{
    {FsyncChannel::kDisabled, "off"},
    {FsyncChannel::kTempOutL, "temp"},
    {FsyncChannel::kGyroXoutL, "gyro-x"},
    {FsyncChannel::kGyroYoutL, "gyro-y"},
    {FsyncChannel::kGyroZoutL, "gyro-z"},
    {FsyncChannel::kAccelXoutL, "accel-x"},
    {FsyncChannel::kAccelYoutL, "accel-y"},
    {FsyncChannel::kAccelZoutL, "accel-z"},
}};

std::string_view to_string(ClockSource source) noexcept;
std::string_view to_string(FsyncChannel channel) noexcept;
std::optional<ClockSource> parse_clock_source(std::string_view text) noexcept;
std::optional<FsyncChannel> parse_fsync_channel(std::string_view text) noexcept;

struct Mpu9150Config {
  std::uint8_t address = mpu9150::kAddressAd0Low;
  ClockSource clock_source = ClockSource::kPllGyroX;
  /// Sample rate = gyro output rate / (1 + div): 1 kHz with the DLPF on, 8 kHz off.
  std::uint8_t sample_rate_div = 1;
  std::uint8_t dlpf_cfg = 2;  ///< 0-6 (RM 4.3); 2 = 94 Hz accel bandwidth, 3.0 ms delay
  AccelRange accel_range = AccelRange::k4g;
  GyroRange gyro_range = GyroRange::k500dps;
  FsyncChannel fsync_channel = FsyncChannel::kTempOutL;
  bool magnetometer = false;
  /// Upper bound on the magnetometer rate; the chip's I2C master starts an
  /// AK8975 measurement every (1 + I2C_MST_DLY) samples, chosen so that the
  /// interval is at least this rate's period and longer than the 9 ms
  /// measurement. Needs a sample rate of at most 1 kHz.
  double magnetometer_max_rate_hz = 50.0;
  /// false: the sample read stops after TEMP_OUT (8 bytes) and gyro counts are 0.
  /// Ignored when the magnetometer is on (its data follows the gyro registers).
  bool read_gyro = true;
  /// true: the sample read starts one register earlier, at INT_STATUS, so a
  /// read that found no new sample (DATA_RDY_INT clear) is counted exactly.
  /// false (default): the 14-byte read from ACCEL_XOUT_H; a read whose bytes
  /// repeat the previous read bit for bit is counted as a data-ready miss
  /// (sensor noise makes that practically impossible for two real samples).
  bool data_ready_check = false;
  /// Without data_ready_check: from this many consecutive reads that repeat
  /// the previous one bit for bit, the output is taken as frozen and each
  /// repeat is returned as kStale, not as new data, until the data moves
  /// again. A real chip's noise makes even one repeat practically
  /// impossible; three in a row is a stuck chip. Every repeat is counted in
  /// data_ready_misses. 0: never stale (a noise-free simulated signal).
  std::uint32_t repeats_before_stale = 3;
  /// true: the chip samples on its own clock into its FIFO (accelerometer,
  /// temperature with the FSYNC tag where configured, the gyro when read,
  /// the magnetometer's slave-0 bytes when on) and read_fifo() drains it;
  /// read() is then not used.
  bool fifo = false;
  bool int_active_low = false;  ///< INT_PIN_CFG INT_LEVEL
  bool int_open_drain = false;  ///< INT_PIN_CFG INT_OPEN
  bool int_latched = false;     ///< INT_PIN_CFG LATCH_INT_EN (false: 50 us pulse)
  /// Consecutive failed transfers after which the chip is reset and reconfigured.
  std::uint32_t failed_transfers_before_reset = 8;
  /// Whole bring-up sequences tried before bring_up() gives up.
  std::uint32_t bring_up_attempts = 3;
};

/// Why a configuration cannot work (empty when it can). Names the field and the fix.
std::string validate(const Mpu9150Config& config);
/// The chip's sample rate for a configuration, in Hz (nominal, no clock error).
double sample_rate_hz(const Mpu9150Config& config) noexcept;
/// The rate SMPLRT_DIV divides (RM 4.2): 8 kHz with the DLPF off (DLPF_CFG
/// 0 or 7), 1 kHz with it on.
[[nodiscard]] double gyro_output_rate_hz(std::uint8_t dlpf_cfg) noexcept;
/// The SMPLRT_DIV that gives `rate_hz` with this DLPF_CFG, if one does.
[[nodiscard]] std::optional<std::uint8_t> sample_rate_divider(std::uint8_t dlpf_cfg,
                                                              int rate_hz) noexcept;
/// The DLPF's -3 dB bandwidth for DLPF_CFG 0..6 (RM 4.3), accelerometer and gyro.
[[nodiscard]] double accel_bandwidth_hz(std::uint8_t dlpf_cfg) noexcept;
[[nodiscard]] double gyro_bandwidth_hz(std::uint8_t dlpf_cfg) noexcept;

enum class Mpu9150Error : std::uint8_t {
  kNone,
  kInvalidConfig,
  kNoDevice,           ///< the address was not acknowledged
  kBusError,           ///< timeouts or bus errors
  kWrongChip,          ///< WHO_AM_I is not 0x68
  kResetTimeout,       ///< the chip did not answer again after DEVICE_RESET
  kVerifyFailed,       ///< a configuration register did not read back as written
  kNoMagnetometer,     ///< nothing answered at 0x0C on the auxiliary bus
  kWrongMagnetometer,  ///< WIA is not 0x48
};
std::string_view to_string(Mpu9150Error error) noexcept;

struct BringUpResult {
  Mpu9150Error error = Mpu9150Error::kNone;
  std::string message;  ///< names bus, address, what was read and the fix
  std::uint8_t who_am_i = 0;
  [[nodiscard]] bool ok() const noexcept { return error == Mpu9150Error::kNone; }
  explicit operator bool() const noexcept { return ok(); }
};

struct Mpu9150Counters {
  std::uint64_t reads = 0;              ///< successful sample reads
  std::uint64_t bad_transfers = 0;      ///< failed bus transfers of any kind
  std::uint64_t register_checks = 0;    ///< health checks performed
  std::uint64_t bad_registers = 0;      ///< health checks that found a wrong value
  std::uint64_t resets = 0;             ///< DEVICE_RESETs issued, bring-up included
  std::uint64_t recoveries = 0;         ///< reconfigurations completed after a fault
  std::uint64_t data_ready_misses = 0;  ///< reads that found no new sample
  std::uint64_t mag_samples = 0;        ///< new magnetometer measurements seen
  std::uint64_t mag_invalid = 0;        ///< measurements flagged HOFL/DERR
  std::uint64_t fifo_frames = 0;        ///< samples drained from the FIFO
  std::uint64_t fifo_overflows = 0;     ///< drains that found it full (samples lost)
  std::uint64_t fifo_misaligned = 0;    ///< drains whose count was not whole frames
  std::uint64_t fifo_resets = 0;        ///< FIFO_RESETs issued, start included
};

/// What one drain of the FIFO found.
enum class FifoDrainStatus : std::uint8_t {
  kOk,          ///< whole frames, none lost since the previous drain
  kRestarted,   ///< the FIFO was started afresh (bring-up, recovery, after a loss):
                ///< these frames begin a new stream, unrelated in time to the last
  kOverflow,    ///< it was full: samples were lost; it was reset, nothing returned
  kMisaligned,  ///< the count was not a whole number of frames: reset, nothing returned
  kFailed,      ///< a transfer failed; the frames read before it are returned
  kNotReady,    ///< being reset or reconfigured
  kNotFilling,  ///< no sample for longer than the chip's rate allows: it is being reset
};
std::string_view to_string(FifoDrainStatus status) noexcept;

struct FifoDrain {
  FifoDrainStatus status = FifoDrainStatus::kNotReady;
  std::size_t frames = 0;       ///< frames written to the output
  std::size_t frames_left = 0;  ///< whole frames still in the FIFO (the output was full)
  MonoNs count_read_ns = 0;     ///< when FIFO_COUNT had been read
  MonoNs done_ns = 0;           ///< when the last data transfer ended
};

/// Magnetometer reading, in the AK8975's own axes (PS 11.1 shows them
/// relative to the accelerometer's), after the fuse-ROM sensitivity adjustment.
struct MagSample {
  std::array<std::int16_t, 3> raw{};
  Vec3 field_ut = Vec3::Zero();
  bool fresh = false;  ///< a measurement not reported by the previous read()
  bool valid = false;  ///< not overflowed (HOFL) nor read out of time (DERR)
};

enum class Mpu9150State : std::uint8_t {
  kOff,           ///< not brought up
  kReset,         ///< DEVICE_RESET to be written
  kResetWait,     ///< waiting for the reset deadline
  kIdentify,      ///< WHO_AM_I
  kConfigure,     ///< configuration writes, one per step
  kMagnetometer,  ///< AK8975 identification through I2C slave 4 (bring-up only)
  kVerify,        ///< read back, one register per step
  kStartup,       ///< waiting for the gyro start-up time
  kRunning,
  kBackoff,  ///< a recovery failed; waiting before the next attempt
  kFailed,   ///< bring_up() gave up
  kAsleep,   ///< put_to_sleep()
};
std::string_view to_string(Mpu9150State state) noexcept;

/// A configuration register and the bits the health check requires.
struct RegisterCheck {
  std::uint8_t reg = 0;
  std::uint8_t set_bits = 0;
  std::uint8_t clear_bits = 0;
  [[nodiscard]] constexpr bool matches(std::uint8_t value) const noexcept {
    return (value & set_bits) == set_bits && (value & clear_bits) == 0;
  }
};

struct RegisterWrite {
  std::uint8_t reg = 0;
  std::uint8_t value = 0;
  friend bool operator==(const RegisterWrite&, const RegisterWrite&) = default;
};

/// Everything bring-up writes and the health check verifies, derived from a
/// configuration. Pure: tests compare it with the register map.
struct Mpu9150Plan {
  static constexpr std::size_t kMaxWrites = 24;
  std::array<RegisterWrite, kMaxWrites> writes{};  ///< in order, after reset and WHO_AM_I
  std::size_t write_count = 0;
  /// Index in `writes` after which the AK8975 is identified through slave 4
  /// (the I2C master is on; the slaves 0/1 that read it each cycle are not yet).
  std::size_t magnetometer_identify_at = 0;
  std::array<RegisterCheck, kMaxWrites> checks{};
  std::size_t check_count = 0;
  std::uint8_t block_first = mpu9150::kRegAccelXoutH;  ///< sample read start
  std::size_t block_length = mpu9150::kSampleBlockBytes;
  std::size_t accel_offset = 0;      ///< of ACCEL_XOUT_H within the block
  std::uint8_t mst_dly = 0;          ///< I2C_MST_DLY for the magnetometer slaves
  std::uint8_t user_ctrl = 0;        ///< USER_CTRL as configured (FIFO_RESET adds to it)
  std::size_t fifo_frame_bytes = 0;  ///< bytes per sample in the FIFO; 0: FIFO off
  double magnetometer_rate_hz = 0.0;

  [[nodiscard]] std::span<const RegisterWrite> write_list() const noexcept {
    return {writes.data(), write_count};
  }
  [[nodiscard]] std::span<const RegisterCheck> check_list() const noexcept {
    return {checks.data(), check_count};
  }
};
Mpu9150Plan plan_configuration(const Mpu9150Config& config) noexcept;

/// The bus work of one FIFO drain of `frames` frames of `frame_bytes`: the
/// FIFO_COUNT read, then the data as one plain I2C read (long_reads) or as
/// SMBus blocks of whole frames, as read_fifo() does it.
struct FifoDrainCost {
  std::uint64_t bits = 0;  ///< on the wire, ACKs and START/STOP included
  std::size_t transfers = 0;
};
FifoDrainCost fifo_drain_cost(std::size_t frame_bytes, std::size_t frames,
                              bool long_reads) noexcept;

/// Frames a reader takes from one chip in one turn of a read before it
/// turns to the other chip: a backlog after a stall is drained alternately,
/// so neither FIFO overflows waiting for the other's (55 frames of one chip
/// take 20 ms in SMBus blocks). A read every 5 ms at 1 kHz is one turn.
inline constexpr std::size_t kFifoTurnFrames = 16;

/// The bus work of reading `frames` frames counted by one FIFO_COUNT read,
/// in turns of `turn_frames` (one data transfer each, or SMBus blocks), as
/// read_fifo() and read_fifo_counted() do it.
FifoDrainCost fifo_read_cost(std::size_t frame_bytes, std::size_t frames, bool long_reads,
                             std::size_t turn_frames = kFifoTurnFrames) noexcept;

/// Human name of a register for messages ("PWR_MGMT_1"), or "" if unknown.
std::string_view mpu9150_register_name(std::uint8_t reg) noexcept;

class Mpu9150 final : public Sensor {
 public:
  Mpu9150(I2cBus& bus, Clock& clock, Mpu9150Config config);

  /// Resets, identifies and configures the chip, waiting on the clock where
  /// the chip needs time; bounded by config.bring_up_attempts.
  BringUpResult bring_up();

  SensorReadStatus read(SensorRead& out) noexcept override;
  /// FIFO mode: reads FIFO_COUNT, then as many whole frames as `out` holds,
  /// oldest first (one plain I2C read where the adapter has them, else SMBus
  /// block reads of whole frames). Never blocks longer than the transfers.
  FifoDrain read_fifo(std::span<SensorRead> out) noexcept;
  /// FIFO mode: as read_fifo(), but of the frames the last count left
  /// behind, without reading FIFO_COUNT again (they are still there: the
  /// FIFO only grew since). Nothing left: no transfer, frames = 0.
  FifoDrain read_fifo_counted(std::span<SensorRead> out) noexcept;
  /// FIFO mode: empties the FIFO (FIFO_RESET), so that the next frames
  /// start a stream, as after bring-up; two chips' streams can start
  /// together this way.
  I2cStatus restart_fifo() noexcept;
  void service() noexcept override;
  [[nodiscard]] bool healthy() const noexcept override { return state_ == Mpu9150State::kRunning; }

  /// Disables the magnetometer slaves and the I2C master, then sets SLEEP.
  void put_to_sleep() noexcept;

  [[nodiscard]] const Mpu9150Counters& counters() const noexcept { return counters_; }
  [[nodiscard]] Mpu9150State state() const noexcept { return state_; }
  [[nodiscard]] const Mpu9150Config& config() const noexcept { return config_; }
  [[nodiscard]] const Mpu9150Plan& plan() const noexcept { return plan_; }
  /// The latest magnetometer reading, updated by read() when the magnetometer is on.
  [[nodiscard]] const MagSample& magnetometer() const noexcept { return mag_; }
  /// Fuse-ROM ASAX/ASAY/ASAZ read at bring-up.
  [[nodiscard]] const std::array<std::uint8_t, 3>& magnetometer_asa() const noexcept {
    return asa_;
  }
  /// The last problem seen (bring-up, health check or recovery), "" if none.
  [[nodiscard]] std::string_view last_error() const noexcept { return last_error_.data(); }

 private:
  enum class StepResult : std::uint8_t { kProgress, kWait, kFailed };

  StepResult step() noexcept;
  StepResult step_reset() noexcept;
  StepResult step_identify() noexcept;
  StepResult step_configure() noexcept;
  StepResult step_verify() noexcept;
  StepResult step_failed(Mpu9150Error error, MonoNs retry_delay_ns) noexcept;
  void begin_recovery() noexcept;
  void enter(Mpu9150State state, MonoNs deadline = 0) noexcept;
  void check_one_register() noexcept;
  void note_failed_transfer(I2cStatus status) noexcept;
  I2cStatus read_fifo_bytes(std::span<std::uint8_t> bytes) noexcept;
  /// Reads up to out.size() of the frames the last FIFO_COUNT left unread.
  FifoDrain read_counted(std::span<SensorRead> out, FifoDrain drain) noexcept;
  void parse_block(std::span<std::uint8_t> block, SensorRead& out) noexcept;
  /// Keeps `block` (parsed) and counts a repeat of the one before: true once
  /// it has repeated repeats_before_stale times in a row (a frozen output).
  bool frozen_after(std::span<const std::uint8_t> block) noexcept;
  void parse_magnetometer(std::span<const std::uint8_t> data) noexcept;

  Mpu9150Error identify_magnetometer() noexcept;
  Mpu9150Error slave4_transfer(bool read, std::uint8_t reg, std::uint8_t out_value,
                               std::uint8_t& in_value) noexcept;
  Mpu9150Error describe_transfer_failure(I2cStatus status, const char* doing) noexcept;
  void set_last_error(const char* format, ...) noexcept __attribute__((format(printf, 2, 3)));

  I2cBus& bus_;
  Clock& clock_;
  Mpu9150Config config_;
  std::string bus_name_;  ///< cached: messages are built on paths that must not allocate
  Mpu9150Plan plan_;
  Mpu9150State state_ = Mpu9150State::kOff;
  MonoNs deadline_ = 0;
  bool bringing_up_ = false;         ///< inside bring_up(): the magnetometer stage is allowed
  bool magnetometer_known_ = false;  ///< WIA and ASA read once; recovery reuses them
  bool recovering_ = false;          ///< a fault is being recovered from
  bool report_recovered_ = false;    ///< the next good read reports kRecovered
  Mpu9150Error pending_error_ = Mpu9150Error::kNone;
  std::size_t step_index_ = 0;
  std::uint32_t step_failures_ = 0;
  std::uint32_t consecutive_failures_ = 0;
  MonoNs backoff_ns_ = 0;
  std::size_t next_check_ = 0;
  std::uint8_t last_who_am_i_ = 0;
  std::uint32_t repeats_ = 0;  ///< consecutive reads equal to the one before
  std::array<std::uint8_t, kI2cMaxBlock> block_{};
  std::array<std::uint8_t, mpu9150::kFifoBytes> fifo_bytes_{};
  bool fifo_fresh_ = false;            ///< the FIFO was reset: the next frames start a stream
  bool fifo_reset_due_ = false;        ///< a failed drain left the FIFO's alignment unknown
  std::size_t fifo_counted_left_ = 0;  ///< frames the last FIFO_COUNT read left unread
  MonoNs fifo_counted_ns_ = 0;         ///< when that count was read
  MonoNs last_fifo_frame_ns_ = 0;      ///< when a drain last found frames (or the FIFO started)
  std::array<std::uint8_t, kI2cMaxBlock> previous_block_{};
  bool have_previous_block_ = false;
  std::array<std::uint8_t, 8> previous_mag_{};
  MagSample mag_;
  std::array<std::uint8_t, 3> asa_{128, 128, 128};
  std::array<double, 3> asa_scale_{1.0, 1.0, 1.0};
  Mpu9150Counters counters_;
  std::array<char, 384> last_error_{};
};

}  // namespace omega
