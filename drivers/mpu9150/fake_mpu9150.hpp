// A model of the MPU-9150 for tests and the daemon's simulated mode: the real
// Mpu9150 driver runs against it through a FakeI2cBus.
//
// Modelled: the register file with reset values and read-only registers;
// DEVICE_RESET that clears itself after reset_duration_ns (while resetting the
// chip NACKs its address by default, or answers zeros: see
// FakeMpu9150Options::nack_while_resetting); SLEEP freezing the data; the
// internal sample clock (gyro output rate 1 kHz with the DLPF on, 8 kHz off,
// divided by 1 + SMPLRT_DIV, with a frequency error in ppm so that two chips
// drift apart as real ones do; CLKIN sources use the CLKIN clock's error
// instead, so two chips on one CLKIN crystal do not drift), advanced lazily
// from the Clock at each access; data registers sampled from an
// ImuSignalSource and quantised with omega::quantize at the configured
// ranges; the FSYNC latch; INT_STATUS DATA_RDY_INT; the I2C master with slaves
// 0-4 and I2C_MST_DLY towards the AK8975; I2C bypass (the AK8975 then appears
// on the main bus at 0x0C, and the FakeI2cBus reports a collision when two
// chips do this at once); the FIFO (below).
// Not modelled: the DMP, self-test, cycle mode, the DLPF's filtering (the
// source supplies the signal it wants the chip to see), gyro start-up,
// SLV3_FIFO_EN.
//
// FIFO (RM 4.6, 4.30, 4.31): with USER_CTRL FIFO_EN set, each internal
// sample appends the registers FIFO_EN selects, in register order (accel,
// temperature, gyro X/Y/Z, then each selected slave's EXT_SENS_DATA bytes),
// as they read after the sample, FSYNC latch bit included. 1,024 bytes deep:
// a full FIFO drops its oldest bytes for each new sample and sets INT_STATUS
// FIFO_OFLOW_INT (when enabled), so the frame boundary is lost. Reading
// FIFO_COUNT_H latches the count that FIFO_COUNT_L then reads; FIFO_R_W pops
// a byte, a burst from it keeps popping, and an empty FIFO repeats the last
// byte read. USER_CTRL FIFO_RESET and any chip reset empty it.
//
// FSYNC (RM 4.3): a rising edge of the pin sets the latch; at each internal
// sample the latch is written into bit 0 of the EXT_SYNC_SET register and then
// reset to the pin's current level. A strobe shorter than a sample period is
// therefore reported in exactly one sample (the first one after it), and a pin
// held high reads 1 in every sample.
//
// Threading: set_fsync_level() may be called from another thread than the bus
// (a trigger thread in the simulated daemon); every entry point takes a mutex.
#pragma once

#include <array>
#include <cstdint>
#include <mutex>
#include <optional>

#include "clock/clock.hpp"
#include "gpio/pwm_waveform.hpp"
#include "i2c/fake_i2c_bus.hpp"
#include "mpu9150/fake_ak8975.hpp"
#include "mpu9150/mpu9150_registers.hpp"
#include "omega/imu_source.hpp"
#include "omega/types.hpp"

namespace omega {

struct FakeMpu9150Options {
  /// Frequency error of the chip's own time base (internal oscillator and
  /// gyro PLL), in parts per million: +50 samples 50 ppm fast.
  double clock_error_ppm = 0.0;
  /// Error of the clock wired to CLKIN; nullopt = nothing wired, and the
  /// sample clock stops if CLKSEL selects CLKIN.
  std::optional<double> clkin_error_ppm;
  /// How long DEVICE_RESET takes. The register map asks the host to wait
  /// 100 ms; a model that takes that long catches a driver that waits less.
  MonoNs reset_duration_ns = mpu9150::kResetDelayNs;
  /// While resetting: true NACKs the address, false ACKs and reads zeros
  /// (writes are then ignored).
  bool nack_while_resetting = true;
  std::uint8_t who_am_i = mpu9150::kWhoAmIValue;  ///< e.g. 0x71 to pose as an MPU-9250
  bool has_magnetometer = true;                   ///< false: an MPU-6050
  FakeAk8975Options magnetometer;
};

class FakeMpu9150 final : public FakeI2cDevice {
 public:
  /// `source` may be null (the chip then sees zero motion at 25 degC); it must
  /// outlive the fake otherwise.
  FakeMpu9150(Clock& clock, ImuSignalSource* source, FakeMpu9150Options options);

  // FakeI2cDevice
  bool acknowledge_address() noexcept override;
  bool write_register(std::uint8_t reg, std::uint8_t value) noexcept override;
  std::uint8_t read_register(std::uint8_t reg) noexcept override;
  void read_registers(std::uint8_t first, std::span<std::uint8_t> out) noexcept override;
  FakeI2cDevice* pass_through(std::uint8_t address) noexcept override;
  void power_on_reset() noexcept override;

  /// The FSYNC pin. Called by the fake GPIO line at the strobe's edges.
  void set_fsync_level(bool level) noexcept;
  /// The FSYNC pin driven by a hardware PWM from now on: each sample's latch
  /// is what `wave` did since the sample before (a rising edge, or high at
  /// it), whenever the sample is taken; set_fsync_level() is ignored.
  void drive_fsync(const PwmWaveform& wave) noexcept;

  // --- Fault knobs ---
  /// A brown-out: every register back to its reset value (SLEEP set), the
  /// AK8975 too, at once.
  void brown_out() noexcept;
  /// The data registers stop changing (the same sample repeats) while the
  /// sample clock and DATA_RDY keep going.
  void set_stuck_output(bool stuck) noexcept;
  /// The next `strobes` rising edges on FSYNC are not latched (a broken wire).
  void miss_strobes(std::uint32_t strobes) noexcept;
  void set_source(ImuSignalSource* source) noexcept;
  void set_magnetic_field(const Vec3& field_ut) noexcept;
  // Vanishing from the bus is FakeI2cBus::vanish().

  // --- Observation. These bring the model up to the clock's now (samples,
  // reset completion) but have none of a bus read's side effects (clearing
  // INT_STATUS, I2C_MST_STATUS). ---
  [[nodiscard]] std::uint8_t peek_register(std::uint8_t reg) noexcept;
  /// Internal samples taken since construction (across resets).
  [[nodiscard]] std::uint64_t samples_taken() noexcept;
  [[nodiscard]] MonoNs last_sample_ns() noexcept;
  /// Current sample period in ns, clock error included (0 if the clock is stopped).
  [[nodiscard]] double sample_period_ns() noexcept;
  [[nodiscard]] bool resetting() noexcept;
  [[nodiscard]] std::uint64_t device_resets() const noexcept;
  /// Bytes in the FIFO now, and samples that pushed bytes out of a full one.
  [[nodiscard]] std::size_t fifo_bytes() noexcept;
  [[nodiscard]] std::uint64_t fifo_overflows() noexcept;
  /// The AK8975 model (not thread-safe against a running chip: for tests).
  [[nodiscard]] FakeAk8975& magnetometer() noexcept { return ak_; }

 private:
  void advance_to(MonoNs t) noexcept;
  void take_sample(MonoNs t, std::uint64_t samples_after) noexcept;
  void run_master(MonoNs t) noexcept;
  void run_slave(int slave, bool due, MonoNs& aux_t, std::size_t& ext_offset) noexcept;
  void run_slave4(MonoNs& aux_t) noexcept;
  void write_sample_registers(const RawImu& raw) noexcept;
  void reanchor(MonoNs t) noexcept;
  void load_reset_values() noexcept;
  void finish_reset_if_due(MonoNs t) noexcept;
  [[nodiscard]] bool sampling() const noexcept;
  [[nodiscard]] double compute_period_ns() const noexcept;
  std::uint8_t read_locked(std::uint8_t reg) noexcept;
  [[nodiscard]] bool fifo_accepting() const noexcept;
  [[nodiscard]] std::size_t fifo_frame_bytes() const noexcept;
  void push_fifo_frame() noexcept;
  bool push_fifo_byte(std::uint8_t byte) noexcept;
  std::uint8_t pop_fifo_byte() noexcept;
  void clear_fifo() noexcept;
  bool write_locked(std::uint8_t reg, std::uint8_t value) noexcept;

  mutable std::mutex mutex_;
  Clock& clock_;
  ImuSignalSource* source_;
  FakeMpu9150Options options_;
  FakeAk8975 ak_;
  std::array<std::uint8_t, mpu9150::kRegisterCount> regs_{};

  bool resetting_ = false;
  MonoNs reset_done_ns_ = 0;
  std::uint64_t device_resets_ = 0;

  // Sample clock: sample k of the current run falls at anchor + k * period.
  double period_ns_ = 0.0;
  MonoNs anchor_ns_ = 0;
  std::uint64_t next_index_ = 1;
  std::uint64_t samples_taken_ = 0;
  MonoNs last_sample_ns_ = 0;

  std::optional<PwmWaveform> fsync_wave_;
  bool fsync_pin_ = false;
  bool fsync_latch_ = false;
  std::uint32_t strobes_to_miss_ = 0;
  bool ignoring_strobe_ = false;  ///< inside a strobe this chip does not see
  bool stuck_ = false;
  bool have_held_sample_ = false;
  RawImu held_sample_{};

  std::array<std::uint8_t, mpu9150::kFifoBytes> fifo_{};  ///< a ring
  std::size_t fifo_head_ = 0;                             ///< the oldest byte
  std::size_t fifo_size_ = 0;
  std::uint16_t fifo_count_latch_ = 0;  ///< FIFO_COUNT as FIFO_COUNT_H last latched it
  std::uint8_t fifo_last_byte_ = 0;     ///< what an empty FIFO_R_W repeats
  std::uint64_t fifo_overflows_ = 0;
};

}  // namespace omega
