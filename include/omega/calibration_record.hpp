// The calibration record: what a calibration file holds, and its TOML form.
//
// Pure functions on strings; the caller does the file I/O (and writes files
// atomically). Layout of format version 1, SI units in the key names:
//
//   format_version = 1
//   method = "relative"                      # to_string(CalibrationMethod)
//   created_utc = 2024-05-01T12:00:00Z       # TOML date-time, must be UTC
//   [configuration]                          # all keys optional
//   identity = "pendulum rig, arm B"         # free-form
//   accel_range = "2g"                       # 2g 4g 8g 16g
//   gyro_range = "250"                       # 250 500 1000 2000 (degrees/s)
//   sample_rate_hz = 1000.0
//   baseline_m = [0.533, 0.0, 0.0]           # d = p2 - p1, body axes
//   [[sensor]]                               # exactly two: sensor 1, then sensor 2
//   address = 0x68                           # 7-bit I2C address
//   [sensor.accel]                           # corrected = matrix * reading + offset
//   matrix = [[k00, k01, k02], [k10, k11, k12], [k20, k21, k22]]
//   offset_mps2 = [c0, c1, c2]
//   [[sensor.accel.fit]]                     # zero or more, innermost first
//   method = "six-position"
//   rms_residual_mps2 = 0.0021
//   condition_number = 1.732
//   pose_residuals_mps2 = [[x, y, z], ...]   # one per pose, at least 4
//   [sensor.gyro]                            # the same with offset_radps,
//   ...                                      # rms_residual_radps, pose_residuals_radps
//
// A matrix must be invertible; the only exception is an accelerometer map
// whose fits include the in-plane method, which discards one axis (rank 2).
// Unknown keys are errors (a misspelt key must not be silently ignored). A
// file with a newer format_version is refused, never half-read.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "omega/affine.hpp"
#include "omega/calibration.hpp"
#include "omega/types.hpp"
#include "omega/units.hpp"

namespace omega {

/// The record format this build writes, and the newest it reads.
inline constexpr int kCalibrationFormatVersion = 1;
/// I2C addresses of sensor 1 (AD0 low) and sensor 2 (AD0 high).
inline constexpr std::array<std::uint8_t, 2> kDefaultSensorAddresses{0x68, 0x69};

/// The configuration a calibration was taken with. Empty/unset members are
/// "not recorded" and are not compared.
struct CalibrationConfig {
  std::string identity;  ///< free-form: rig, mounting, operator
  std::optional<AccelRange> accel_range;
  std::optional<GyroRange> gyro_range;
  std::optional<double> sample_rate_hz;  ///< > 0
  std::optional<Vec3> baseline_m;        ///< d = p2 - p1 in body axes, metres
};

struct CalibrationRecord {
  CalibrationMethod method = CalibrationMethod::kRelative;  ///< the procedure that was run
  /// Whole seconds; sub-second digits in a file are dropped.
  std::chrono::sys_seconds created_utc{};
  std::array<std::uint8_t, 2> addresses = kDefaultSensorAddresses;  ///< sensor 1, sensor 2
  CalibrationConfig configuration;
  CalibrationSet set;
  /// Reports of the fits that produced set.accel[i] / set.gyro[i], innermost
  /// first (e.g. sensor 2: its own six-position fit, then the relative fit).
  std::array<std::vector<FitReport>, 2> accel_fits;
  std::array<std::vector<FitReport>, 2> gyro_fits;
};

/// The record as a TOML document (format kCalibrationFormatVersion; doubles
/// round-trip exactly). Throws CalibrationError naming the field if the record
/// is one that parse_calibration_toml would refuse.
std::string write_calibration_toml(const CalibrationRecord& record);

/// Parses and validates a record. source_name (e.g. the file path) starts
/// every error message, followed by the line, the key, the value given and
/// what is allowed. Throws CalibrationError.
CalibrationRecord parse_calibration_toml(std::string_view text, std::string_view source_name);

/// Every key set in both configurations that differs, as one message naming
/// both values, or nothing if they agree. Baselines agree within 1e-6 m,
/// sample rates within 1e-9 relative.
std::optional<std::string> configuration_mismatch(const CalibrationConfig& recorded,
                                                  const CalibrationConfig& running);

/// FNV-1a, 64 bit, of a calibration file's bytes, as 16 hex digits: what
/// STATUS and a recording's header call the file's digest, to tell two
/// versions of one file apart.
std::string fnv1a64_hex(std::string_view bytes);

}  // namespace omega
