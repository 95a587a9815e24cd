// The sensor chain the sampling thread owns: bus, both MPU-9150 drivers, the
// trigger and the acquisition that pairs their reads.
//
// On hardware: LinuxI2cBus, the configured GPIO trigger. Simulated: the same
// Mpu9150 drivers and the same trigger code run against a FakeI2cBus (which
// spends real bus time on the monotonic clock) carrying two FakeMpu9150s,
// strobed through a FakeGpioOutputLine and fed by the simulator's pendulum,
// so the daemon in simulation exercises everything but the kernel interfaces.
#pragma once

#include <array>
#include <memory>
#include <stdexcept>
#include <string>

#include "acquisition/fifo_acquisition.hpp"
#include "acquisition/sync_acquisition.hpp"
#include "acquisition/sync_timing.hpp"
#include "clock/clock.hpp"
#include "gpio/sysfs_pwm.hpp"
#include "gpio/trigger.hpp"
#include "i2c/i2c_bus.hpp"
#include "mpu9150/mpu9150.hpp"
#include "omegad/config.hpp"
#include "omegad/fault_schedule.hpp"

namespace omega {
class FakeMpu9150;
namespace sim {
class MotionProfile;
class SimulatedImuSource;
}  // namespace sim
}  // namespace omega

namespace omega::service {

/// A rig that cannot be built or brought up; what() names the part and the fix.
class RigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What the configuration implies for the drivers, worked out without
/// touching hardware (so --check-config can report it too).
struct RigPlan {
  std::array<Mpu9150Config, 2> sensors;
  SyncTimingPlan timing;
  AcquisitionConfig acquisition;
  /// The trigger's period: one pair (strobe mode), one read (FIFO mode).
  MonoNs tick_period_ns = 0;
  MonoNs sample_period_ns = 0;
  /// FIFO mode ([sampling] mode = "fifo").
  bool fifo = false;
  FifoAcquisitionConfig fifo_acquisition;
  MonoNs strobe_dither_ns = 0;  ///< FIFO mode's gpio-out strobes: see PeriodicTiming
  /// trigger.mode = "pwm": the PWM's period and high time. A pair each
  /// period in strobe mode; in FIFO mode a strobe every 20 ms or so, a whole
  /// number of sample periods and 0.382 of one, so that the strobes fall at
  /// every phase of the chips' clocks in turn.
  MonoNs pwm_period_ns = 0;
  MonoNs pwm_duty_ns = 0;
  /// The share of the reader's time the drains of both chips take, with
  /// plain I2C reads and with SMBus blocks (every adapter has those).
  double fifo_bus_share = 0.0;
  double fifo_smbus_share = 0.0;
};

/// Throws RigError when the pair rate does not fit the bus and the chips.
RigPlan plan_rig(const Config& config);

/// trigger.mode = "pwm": the channel [trigger] names, at the plan's period.
PwmSpec pwm_spec(const Config& config, const RigPlan& plan);

/// What the plan means for the pairs, in one line (the start-up log and
/// --check-config).
std::string describe_plan(const Config& config, const RigPlan& plan);

/// The noise bandwidth of one accelerometer sample: the chip's DLPF
/// (DLPF_CFG, RM-MPU-9150A section 4.3) as a one-pole equivalent, pi/2 times
/// its -3 dB bandwidth, at most the Nyquist band of the chip's sample rate.
/// The estimators weigh the pairs by it, and the simulated chips (which do
/// not filter) are given noise of that bandwidth.
double accel_noise_bandwidth_hz(const SensorsConfig& sensors);
double gyro_noise_bandwidth_hz(const SensorsConfig& sensors);

/// The simulator's truth at one instant, about the configured axis.
struct Truth {
  double omega = 0.0;  ///< rad/s
  double alpha = 0.0;  ///< rad/s^2
};

class SensorRig {
 public:
  /// Opens the bus and the trigger line (or builds the simulated rig).
  /// Throws RigError naming the device and the fix.
  SensorRig(const Config& config, const RigPlan& plan, Clock& clock);
  ~SensorRig();
  SensorRig(const SensorRig&) = delete;
  SensorRig& operator=(const SensorRig&) = delete;

  /// Resets, identifies and configures both chips. Throws RigError with the
  /// driver's message (bus, address, what was read).
  void bring_up();
  /// Sensors to sleep at shutdown.
  void put_to_sleep() noexcept;

  [[nodiscard]] PairSource& acquisition() noexcept { return *acquisition_; }
  /// FIFO mode's acquisition (its clocks and drains, for STATUS); null in strobe mode.
  [[nodiscard]] const FifoAcquisition* fifo() const noexcept { return fifo_; }
  [[nodiscard]] FifoAcquisition* fifo() noexcept { return fifo_; }
  [[nodiscard]] Trigger& trigger() noexcept { return *trigger_; }
  [[nodiscard]] const Mpu9150& sensor(std::size_t i) const noexcept { return *sensors_[i]; }
  [[nodiscard]] bool simulated() const noexcept { return simulated_; }
  /// Simulated only: the truth at t (CLOCK_MONOTONIC). False on hardware.
  bool truth(MonoNs t, Truth& out) const noexcept;
  /// When, after its tick, a pair's samples were taken on average: each chip
  /// returns its newest sample before the read, which starts read_delay after
  /// the strobe, so the sample lies within one chip period before that.
  /// 0 in FIFO mode, where a pair's time is its samples' instant.
  [[nodiscard]] MonoNs sample_offset_ns() const noexcept { return sample_offset_ns_; }
  /// One line for the start-up log.
  [[nodiscard]] std::string describe() const;
  /// The simulated rig's [[simulation.faults]] and their progress; null without.
  [[nodiscard]] const FaultInjectingTrigger* fault_schedule() const noexcept {
    return fault_schedule_;
  }

 private:
  void build_simulated(const Config& config, const RigPlan& plan, Clock& clock);
  void build_hardware(const Config& config, const RigPlan& plan, Clock& clock);

  bool simulated_ = false;
  MonoNs sample_offset_ns_ = 0;
  Vec3 sign_axis_ = Vec3::UnitY();
  std::string description_;
  // Declaration order is destruction order reversed: the simulated parts
  // outlive the bus that routes to them and the drivers that use it.
  std::shared_ptr<const sim::MotionProfile> motion_;
  std::array<std::unique_ptr<sim::SimulatedImuSource>, 2> sources_;
  std::array<std::unique_ptr<ShockableSource>, 2> shockable_;  ///< with [[simulation.faults]]
  std::array<std::unique_ptr<FakeMpu9150>, 2> chips_;
  std::unique_ptr<I2cBus> bus_;
  std::array<std::unique_ptr<Mpu9150>, 2> sensors_;
  std::unique_ptr<Trigger> trigger_;
  const FaultInjectingTrigger* fault_schedule_ = nullptr;  ///< inside trigger_, or null
  std::unique_ptr<PairSource> acquisition_;
  FifoAcquisition* fifo_ = nullptr;  ///< acquisition_ in FIFO mode
};

}  // namespace omega::service
