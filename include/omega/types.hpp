// Core value types shared by the whole pipeline.
//
// Conventions, everywhere in the project:
//  - SI units: m/s^2 for specific force, rad/s for rates, rad/s^2, metres, seconds.
//  - Timestamps are int64 nanoseconds of CLOCK_MONOTONIC (MonoNs).
//  - Vectors are in a sensor's own axes until calibration has mapped them into
//    the body axes (sensor 1's axes after calibration).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

namespace omega {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using MonoNs = std::int64_t;

/// Standard gravity (ISO 80000-3), used to convert between g and m/s^2.
inline constexpr double kStandardGravity = 9.80665;
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;
inline constexpr MonoNs kNsPerSecond = 1'000'000'000;

/// Raw 16-bit counts of one MPU-9150 read (ACCEL, TEMP, GYRO, in register order).
struct RawImu {
  std::array<std::int16_t, 3> accel{};
  std::int16_t temperature = 0;
  std::array<std::int16_t, 3> gyro{};
};

/// One sensor's reading in SI units, in that sensor's axes.
struct ImuSample {
  Vec3 accel_mps2 = Vec3::Zero();  ///< specific force
  Vec3 gyro_radps = Vec3::Zero();
  double temperature_c = 0.0;
  bool accel_saturated = false;  ///< a raw accelerometer count sat at a full-scale limit
  bool gyro_saturated = false;
};

/// Flags carried by a SamplePair from acquisition into the pipeline.
enum PairFlag : std::uint32_t {
  kPairHardwareSync = 1u << 0,  ///< both chips were strobed by one hardware trigger
  kPairTagMismatch =
      1u << 1,  ///< the FSYNC tags disagree, or one is missing on a synchronous trigger
  kPairAfterMissedTick = 1u << 2,
  kPairOverrun = 1u << 3,          ///< the reads did not finish before the next tick
  kPairSensorFault = 1u << 4,      ///< at least one read failed; values are not valid
  kPairSensorRecovered = 1u << 5,  ///< first pair after a sensor was reset and reconfigured
  /// The time since the previous tick was off its nominal period (times the
  /// ticks lost between) by more than a quarter period: a trigger that jitters.
  kPairIrregularTick = 1u << 6,
  /// FIFO acquisition: the chips' clocks are not yet fitted to the strobes
  /// (at start, after a FIFO restart), so the two values of the pair may be
  /// up to about a sample period apart in time.
  kPairTimingUnsettled = 1u << 7,
};

/// Both sensors' readings for one trigger tick.
struct SamplePair {
  std::uint64_t seq = 0;
  MonoNs tick_ns = 0;                       ///< the trigger tick
  std::array<MonoNs, 2> read_done_ns{};     ///< completion time of each sensor's block read
  std::array<std::uint8_t, 2> fsync_tag{};  ///< latched FSYNC bit of each chip (0/1)
  std::array<RawImu, 2> raw{};
  std::array<ImuSample, 2> imu{};
  std::uint32_t flags = 0;  ///< PairFlag bits
};

}  // namespace omega
