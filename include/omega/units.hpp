// Conversion of MPU-9150 raw counts to SI units.
//
// Sensitivities are those of the MPU-9150 product specification (PS-MPU-9150A,
// section 6.1 gyroscope and 6.2 accelerometer) and the register map
// (RM-MPU-9150A, section 4.4/4.5 FS_SEL / AFS_SEL, 4.18 TEMP_OUT).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "omega/names.hpp"
#include "omega/types.hpp"

namespace omega {

/// Accelerometer full-scale range (AFS_SEL value is the enumerator).
enum class AccelRange : std::uint8_t { k2g = 0, k4g = 1, k8g = 2, k16g = 3 };
/// Gyro full-scale range (FS_SEL value is the enumerator).
enum class GyroRange : std::uint8_t { k250dps = 0, k500dps = 1, k1000dps = 2, k2000dps = 3 };

/// LSB per g: 16384, 8192, 4096, 2048.
double accel_lsb_per_g(AccelRange range);
/// LSB per degree/s: 131, 65.5, 32.8, 16.4.
double gyro_lsb_per_dps(GyroRange range);
/// Full-scale magnitude in SI: m/s^2 and rad/s.
double accel_full_scale_mps2(AccelRange range);
double gyro_full_scale_radps(GyroRange range);

/// The ranges' names in configurations, calibration records, recordings and
/// STATUS: one table each, both directions (omega/names.hpp).
inline constexpr std::array<NamedValue<AccelRange>, 4> kAccelRangeNames{{
    {AccelRange::k2g, "2g"},
    {AccelRange::k4g, "4g"},
    {AccelRange::k8g, "8g"},
    {AccelRange::k16g, "16g"},
}};
/// Degrees per second.
inline constexpr std::array<NamedValue<GyroRange>, 4> kGyroRangeNames{{
    {GyroRange::k250dps, "250"},
    {GyroRange::k500dps, "500"},
    {GyroRange::k1000dps, "1000"},
    {GyroRange::k2000dps, "2000"},
}};

/// Parses "2g"/"4g"/"8g"/"16g" and "250"/"500"/"1000"/"2000" (degrees per second).
std::optional<AccelRange> parse_accel_range(std::string_view text);
std::optional<GyroRange> parse_gyro_range(std::string_view text);
std::string_view to_string(AccelRange range);
std::string_view to_string(GyroRange range);

/// Temperature in degrees Celsius: raw/340 + 36.53 (RM-MPU-9150A section 4.18).
double temperature_from_raw(std::int16_t raw);

/// Converts one raw read to SI, flagging any channel whose count sits at the
/// signed 16-bit limit as saturated.
ImuSample to_si(const RawImu& raw, AccelRange accel_range, GyroRange gyro_range);

/// The inverse, as the chip's ADC does it: rounds to the nearest count and
/// clamps to the signed 16-bit range (saturation). Used by the simulator and
/// the fake chip so both quantise exactly alike.
RawImu quantize(const ImuSample& analog, AccelRange accel_range, GyroRange gyro_range);

}  // namespace omega
