// The validity rules of the calibration record (calibration_record.hpp),
// shared by its writer (calibration_record_writer.cpp) and its reader
// (calibration_record.cpp), so that nothing is ever written that could not
// be read back. Each problem function returns the problem, or an empty
// string. Private to the calibration module.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "omega/calibration_record.hpp"
#include "pose_spread.hpp"

namespace omega::calibration_detail {

inline constexpr std::array<CalibrationMethod, 6> kAllMethods{
    CalibrationMethod::kGeneralSensorModel, CalibrationMethod::kGeneralCorrectionModel,
    CalibrationMethod::kSixPosition,        CalibrationMethod::kInPlane,
    CalibrationMethod::kRelative,           CalibrationMethod::kStillGyroBias};

// A matrix whose singular values differ by more than this is no calibration
// of a working sensor; it would amplify noise a million-fold in some direction.
inline constexpr double kMinMatrixRcond = 1e-6;
// Valid 7-bit I2C addresses outside the reserved ranges (I2C-bus spec, 3.1.12).
inline constexpr std::int64_t kMinI2cAddress = 0x08;
inline constexpr std::int64_t kMaxI2cAddress = 0x77;

inline std::string matrix_problem(const Mat3& m, bool may_drop_one_axis) {
  if (!m.allFinite()) return "has a non-finite entry";
  const Vec3 s = singular_values(m);
  if (s(0) > 0.0 && s(2) >= kMinMatrixRcond * s(0)) return {};
  if (may_drop_one_axis && s(0) > 0.0 && s(1) >= kMinMatrixRcond * s(0)) return {};
  char buf[160];
  std::snprintf(buf, sizeof buf, "is singular (singular values %g, %g, %g)", s(0), s(1), s(2));
  return std::string(buf) +
         (may_drop_one_axis ? ": even the in-plane method keeps two axes"
                            : ": a calibration matrix must be invertible (only an accelerometer "
                              "map fitted with the in-plane method may drop one axis)");
}

inline bool includes_in_plane(const std::vector<FitReport>& fits) {
  for (const FitReport& f : fits) {
    if (f.method == CalibrationMethod::kInPlane) return true;
  }
  return false;
}

inline std::string address_problem(std::int64_t address) {
  if (address >= kMinI2cAddress && address <= kMaxI2cAddress) return {};
  return "is not a usable 7-bit I2C address";
}

inline std::string fit_problem(const FitReport& fit) {
  if (!(std::isfinite(fit.rms_residual) && fit.rms_residual >= 0.0)) {
    return "rms residual must be a finite number >= 0";
  }
  if (!(std::isfinite(fit.condition_number) && fit.condition_number >= 1.0)) {
    return "condition number must be a finite number >= 1";
  }
  if (fit.pose_residuals.size() < kMinPoses) return "a fit has at least 4 pose residuals";
  for (const Vec3& r : fit.pose_residuals) {
    if (!r.allFinite()) return "pose residuals must be finite";
  }
  return {};
}

inline std::optional<CalibrationMethod> parse_method(std::string_view name) {
  for (CalibrationMethod m : kAllMethods) {
    if (to_string(m) == name) return m;
  }
  return std::nullopt;
}

inline std::string method_names() {
  std::string out = "one of ";
  for (std::size_t i = 0; i < kAllMethods.size(); ++i) {
    if (i > 0) out += i + 1 == kAllMethods.size() ? " or " : ", ";
    out += '"' + std::string(to_string(kAllMethods[i])) + '"';
  }
  return out;
}

inline std::string sensor_path(std::size_t i) {
  return "sensor[" + std::to_string(i) + "]";
}

struct Channel {
  std::string_view name;  // "accel" / "gyro"
  std::string_view unit;  // key suffix: "mps2" / "radps"
  std::string_view unit_text;
};
inline constexpr Channel kAccel{"accel", "mps2", "m/s^2"};
inline constexpr Channel kGyro{"gyro", "radps", "rad/s"};

}  // namespace omega::calibration_detail
