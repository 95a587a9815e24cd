// The daemon's configuration: one typed struct, loaded from TOML and validated
// key by key before anything touches hardware.
//
// Every key of every table is known here; an unknown key is an error (a typo
// must not silently fall back to a default). Each error names the file, the
// line and column, the key, the value given and what is allowed, so a user can
// fix the file without reading the source. docs/configuration.md documents
// every key with its default.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "gpio/gpio_line.hpp"
#include "gpio/trigger.hpp"
#include "mpu9150/mpu9150.hpp"
#include "omega/estimators.hpp"
#include "omega/names.hpp"
#include "omega/types.hpp"
#include "omega/units.hpp"

namespace omega::service {

// The configuration's own choices, each with one table of names that the
// reader, to_string() and STATUS share (omega/names.hpp). The trigger's mode
// and edge, the ranges and the clock source are the drivers' and the core's
// enums, read by their own tables.
enum class SensorSource : std::uint8_t { kHardware, kSimulated };
inline constexpr std::array<NamedValue<SensorSource>, 2> kSensorSourceNames{{
    {SensorSource::kHardware, "hardware"},
    {SensorSource::kSimulated, "simulated"},
}};
enum class EstimatorKind : std::uint8_t { kFused, kCentripetal, kTangential };
inline constexpr std::array<NamedValue<EstimatorKind>, 3> kEstimatorKindNames{{
    {EstimatorKind::kFused, "fused"},
    {EstimatorKind::kCentripetal, "centripetal"},
    {EstimatorKind::kTangential, "tangential"},
}};
/// What the simulated chips add to the truth: what remains after a good
/// calibration (bias, scale, misalignment) plus white noise; noise only;
/// nothing; the errors of parts fresh from the reel.
enum class SimErrors : std::uint8_t { kResidual, kNoise, kNone, kUncalibrated };
inline constexpr std::array<NamedValue<SimErrors>, 4> kSimErrorsNames{{
    {SimErrors::kResidual, "residual"},
    {SimErrors::kNoise, "noise"},
    {SimErrors::kNone, "none"},
    {SimErrors::kUncalibrated, "uncalibrated"},
}};

struct SensorsConfig {
  SensorSource source = SensorSource::kHardware;
  std::string bus = "/dev/i2c-1";
  /// SCL rate the bus runs at (on a Pi: dtparam=i2c_arm_baudrate). It decides
  /// how long a read takes, hence the fastest pair rate; the simulated bus
  /// charges transfers at this rate.
  int bus_khz = 400;
  /// Sensor 1 (the reference; the body axes are its axes) and sensor 2.
  std::array<std::uint8_t, 2> addresses{0x68, 0x69};
  AccelRange accel_range = AccelRange::k4g;
  GyroRange gyro_range = GyroRange::k500dps;
  int dlpf_cfg = 1;  ///< DLPF_CFG 0..6; 1 keeps the accelerometer's 1 kHz with 184 Hz bandwidth
  /// The chips' internal sample rate: 1 kHz / (1 + SMPLRT_DIV) (8 kHz with dlpf_cfg 0).
  int sample_rate_hz = 1000;
  /// CLKSEL, by the driver's names (kClockSourceNames).
  ClockSource clock_source = ClockSource::kPllGyroX;
  bool magnetometer = false;
};

struct TriggerConfig {
  TriggerMode mode = TriggerMode::kGpioOut;
  std::string chip = "gpiochip0";
  /// A line name ("GPIO17") or an offset ("17").
  std::string line = "GPIO17";
  GpioEdge edge = GpioEdge::kRising;  ///< gpio-in only; one edge per tick, so never kBoth
  /// pwm: the kernel's PWM chip and channel that strobe FSYNC; `line` is
  /// where the strobe comes back for its edges' timestamps.
  std::string pwm_chip = "pwmchip0";
  int pwm_channel = 0;
  std::string pwm_sysfs = "/sys/class/pwm";  ///< the kernel's PWM class directory
};

/// How pairs are taken (docs/configuration.md, [sampling] mode).
enum class AcquisitionMode : std::uint8_t {
  kStrobe,  ///< one strobe and two register reads per pair, timed by the host
  kFifo,    ///< both chips sample on their own clocks into their FIFOs, drained in bursts
};
inline constexpr std::array<NamedValue<AcquisitionMode>, 2> kAcquisitionModeNames{{
    {AcquisitionMode::kStrobe, "strobe"},
    {AcquisitionMode::kFifo, "fifo"},
}};
/// The longest FIFO read period: the FIFO's 72 ms at 1 kHz with the gyro, less room.
inline constexpr double kMaxReadPeriodMs = 50.0;
struct SamplingConfig {
  AcquisitionMode mode = AcquisitionMode::kStrobe;
  /// FIFO mode: how often both FIFOs are drained (and, with gpio-out, strobed).
  double read_period_ms = 5.0;
  /// Pairs per second: the trigger's rate. Each pair needs the strobe, one
  /// chip sample period, both reads and the health checks (see
  /// drivers/acquisition/sync_timing.hpp); start-up refuses a rate the bus
  /// cannot sustain, naming the fastest that fits.
  int rate_hz = 400;
};

struct OutputConfig {
  /// Highest rate a watcher may ask for; a watch without rate_hz gets every
  /// pair. 0 (the key left out) follows sampling.rate_hz.
  int max_rate_hz = 0;
};

struct FilterConfig {
  int order = 4;
  double cutoff_hz = 10.0;
};

struct EstimatorConfig {
  EstimatorKind kind = EstimatorKind::kFused;
  /// d = p2 - p1, body axes (sensor 1's), metres. The default is the
  /// article's rig at D1: X points along the arm towards the pivot and
  /// sensor 2 is 0.533 m nearer it.
  Vec3 baseline_m = Vec3(0.533, 0.0, 0.0);
  /// omega is reported signed about this body axis (unit vector, perpendicular to d).
  Vec3 sign_axis = Vec3::UnitY();
  /// The residual_* keys: the estimators' error model, and so their sigma.
  CalibrationResiduals residuals;
  /// The gyros may settle the fused estimate's sign (FusedConfig::sign_from_gyro).
  bool sign_from_gyro = true;
  /// The largest bias the gyros' rate may carry, deg/s: the datasheet's
  /// initial zero-rate tolerance, less after a still-gyro-bias calibration.
  double gyro_bias_bound_dps = 20.0;
};

struct CalibrationFileConfig {
  std::string file;       ///< empty: run uncalibrated (estimates lack the "calibrated" flag)
  bool required = false;  ///< a missing file stops start-up instead of a warning
};

/// Where a recording's ref_omega column comes from (docs/recording.md).
enum class RecordReference : std::uint8_t {
  kAuto,   ///< the simulator's truth when simulated, none on hardware
  kNone,   ///< no ref_omega column
  kGyro1,  ///< sensor 1's gyro about estimator.sign_axis
  kTruth,  ///< the simulator's truth (simulated sensors only)
};
inline constexpr std::array<NamedValue<RecordReference>, 4> kRecordReferenceNames{{
    {RecordReference::kAuto, "auto"},
    {RecordReference::kNone, "none"},
    {RecordReference::kGyro1, "gyro1"},
    {RecordReference::kTruth, "truth"},
}};

/// The daemon's own recording of every pair, for unattended runs
/// (docs/recording.md). Written by its own thread from the Publisher, so the
/// sampling loop never waits for the disk.
struct RecordConfig {
  /// Empty: no recording. strftime conversions (e.g. %Y%m%d-%H%M%S) are
  /// expanded with the start time in UTC; an existing file is never
  /// overwritten: "-2", "-3", ... is added before the extension instead.
  std::string file;
  RecordReference reference = RecordReference::kAuto;
  /// FIFO mode: a stream recording beside the file (the chips' own samples,
  /// tags and times), from which replay makes the pairs again.
  bool streams = true;
};

struct RealtimeConfig {
  bool sched_fifo = true;
  int priority = 40;  ///< SCHED_FIFO 1..99
  int cpu = -1;       ///< pin the sampling thread to this CPU; -1 = no pinning
  bool lock_memory = true;
};

struct ServerConfig {
  std::string socket = "/run/omegad/omegad.sock";
  std::uint32_t socket_mode = 0660;
  std::string socket_group;  ///< empty: the daemon's own group
  int max_clients = 32;
  int queue_kib = 256;           ///< per-client output queue
  double stall_timeout_s = 5.0;  ///< a watcher whose queue stays full this long is dropped
  double status_interval_s = 1.0;
};

struct LogConfig {
  std::string level = "info";
  double repeat_interval_s = 10.0;  ///< identical errors are logged at most once per interval
};

/// The simulated rig: the article's pendulum carrying both sensors on one line
/// through the pivot. Sensor 1 sits at sensor1_radius_m from the pivot on the
/// arm (body position (-r, 0, 0): X points towards the pivot), sensor 2 at
/// sensor 1 + estimator.baseline_m.
/// A fault the simulated rig injects (docs/reliability.md): what, on which
/// sensor, when and for how long.
enum class SimFaultKind : std::uint8_t {
  kNack,      ///< the sensor's address is not acknowledged: a NACK storm
  kTimeout,   ///< every transfer to the sensor times out after holding the bus 1 ms
  kReset,     ///< a brown-out: the chip's registers back to their reset values (instant)
  kVanish,    ///< the sensor is gone from the bus, then back power-cycled
  kStuck,     ///< the data registers repeat the same sample
  kSaturate,  ///< a shock of 20 g on the sensor's X axis: the accelerometer clips
  kFsync,     ///< the FSYNC wire is broken: strobes are not latched
  kJitter,    ///< the trigger jitters: each tick (strobe and timestamp) up to jitter_us late
};
inline constexpr std::array<NamedValue<SimFaultKind>, 8> kSimFaultKindNames{{
    {SimFaultKind::kNack, "nack"},
    {SimFaultKind::kTimeout, "timeout"},
    {SimFaultKind::kReset, "reset"},
    {SimFaultKind::kVanish, "vanish"},
    {SimFaultKind::kStuck, "stuck"},
    {SimFaultKind::kSaturate, "saturate"},
    {SimFaultKind::kFsync, "fsync"},
    {SimFaultKind::kJitter, "jitter"},
}};
std::string_view to_string(SimFaultKind kind) noexcept;

struct SimFault {
  SimFaultKind kind = SimFaultKind::kNack;
  int sensor = 2;      ///< 1 or 2
  double at_s = 0.0;   ///< after start-up
  double for_s = 0.0;  ///< how long it lasts (ignored for "reset")
  /// "jitter" only (and required there): the largest delay of a tick, in
  /// microseconds; each tick is late by a pseudo-random amount up to it.
  double jitter_us = 0.0;
};

struct SimulationConfig {
  /// "pendulum": the article's swinging arm. "poses": the body held still in
  /// a cycle of pose_count orientations drawn from seed, pose_hold_s each and
  /// turned to the next over pose_move_s, as an operator sets calibration
  /// poses by hand (to rehearse and test `omegactl calibrate`).
  std::string profile = "pendulum";
  /// Which orientations "poses" cycles through: "random" (pose_count drawn
  /// from seed), "six" (sensor 1's +X, -X, +Y, -Y, +Z, -Z up, in the order
  /// omegactl calibrate six asks for them) or "plane" (the arm at the
  /// article's five angles in sensor 1's X-Z plane, for calibrate plane).
  std::string pose_set = "random";
  double pose_hold_s = 4.0;
  double pose_move_s = 1.0;
  int pose_count = 8;
  double sensor1_radius_m = 1.77;
  double release_deg = 30.0;
  /// The arm is held at release_deg from start-up until this long after it,
  /// so the estimators start on a body at rest, as on a real rig.
  double release_after_s = 1.0;
  /// What the swing's time is measured from. "start": start-up (the arm is
  /// held for release_after_s, then let go: every start meets a body at
  /// rest). "wall": the wall clock, the arm being let go at every multiple
  /// of rerelease_period_s of UTC time, so that a daemon restarted (by its
  /// watchdog, by hand) meets the arm where it would have been, mid-swing,
  /// as on a real rig; release_after_s is then not used.
  std::string motion_clock = "start";
  double damping_per_s = 0.01;  ///< viscous damping c: the energy decays as exp(-c t)
  double rerelease_period_s = 60.0;
  std::uint64_t seed = 1;
  SimErrors sensor_errors = SimErrors::kResidual;
  double clock_error_ppm = 20.0;  ///< sensor 2's internal sample clock against sensor 1's
  /// Fault injection: the trigger stops ticking this long after start-up
  /// (0 = never) for stall_trigger_for_s, as a broken strobe or a hung
  /// timer would; what the watchdog is for.
  double stall_trigger_at_s = 0.0;
  double stall_trigger_for_s = 0.0;
  /// [[simulation.faults]]: faults on the sensors and the bus, in any order.
  std::vector<SimFault> faults;
};

struct Config {
  std::filesystem::path source_file;  ///< where it was loaded from
  SensorsConfig sensors;
  TriggerConfig trigger;
  SamplingConfig sampling;
  OutputConfig output;
  FilterConfig filter;
  EstimatorConfig estimator;
  CalibrationFileConfig calibration;
  RecordConfig record;
  RealtimeConfig realtime;
  ServerConfig server;
  LogConfig log;
  SimulationConfig simulation;  ///< used only when sensors.source = "simulated"
};

/// One problem in a configuration file.
struct ConfigError {
  std::string file;
  std::uint32_t line = 0;  ///< 0 when the problem has no place (a missing key)
  std::uint32_t column = 0;
  std::string key;  ///< dotted, e.g. "sampling.rate_hz"
  std::string message;

  /// "FILE:LINE:COL: KEY: MESSAGE".
  [[nodiscard]] std::string to_string() const;
};

struct ConfigResult {
  std::optional<Config> config;
  std::vector<ConfigError> errors;  ///< all found, in file order; empty when config is set
};

/// Parses and validates; never throws. Relative paths inside the file
/// (calibration.file, server.socket) stay relative to the working directory.
ConfigResult load_config(const std::filesystem::path& file);
/// The same on text already in memory; `name` is used in error messages.
ConfigResult parse_config(std::string_view text, const std::string& name);

std::string_view to_string(SensorSource source) noexcept;
std::string_view to_string(AcquisitionMode mode) noexcept;
std::string_view to_string(EstimatorKind kind) noexcept;
std::string_view to_string(SimErrors errors) noexcept;
std::string_view to_string(RecordReference reference) noexcept;

}  // namespace omega::service
