#include "omega/units.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace omega {

double accel_lsb_per_g(AccelRange range) {
  switch (range) {
    case AccelRange::k2g: return 16384.0;
    case AccelRange::k4g: return 8192.0;
    case AccelRange::k8g: return 4096.0;
    case AccelRange::k16g: return 2048.0;
  }
  return 16384.0;
}

double gyro_lsb_per_dps(GyroRange range) {
  switch (range) {
    case GyroRange::k250dps: return 131.0;
    case GyroRange::k500dps: return 65.5;
    case GyroRange::k1000dps: return 32.8;
    case GyroRange::k2000dps: return 16.4;
  }
  return 131.0;
}

double accel_full_scale_mps2(AccelRange range) {
  return 32768.0 / accel_lsb_per_g(range) * kStandardGravity;
}

double gyro_full_scale_radps(GyroRange range) {
  return 32768.0 / gyro_lsb_per_dps(range) * kDegToRad;
}

std::optional<AccelRange> parse_accel_range(std::string_view text) {
  return value_in<AccelRange>(kAccelRangeNames, text);
}

std::optional<GyroRange> parse_gyro_range(std::string_view text) {
  return value_in<GyroRange>(kGyroRangeNames, text);
}

std::string_view to_string(AccelRange range) {
  return name_in<AccelRange>(kAccelRangeNames, range);
}

std::string_view to_string(GyroRange range) {
  return name_in<GyroRange>(kGyroRangeNames, range);
}

double temperature_from_raw(std::int16_t raw) {
  return raw / 340.0 + 36.53;
}

namespace {
bool at_limit(std::int16_t count) {
  return count == std::numeric_limits<std::int16_t>::max() ||
         count == std::numeric_limits<std::int16_t>::min();
}
}  // namespace

ImuSample to_si(const RawImu& raw, AccelRange accel_range, GyroRange gyro_range) {
  ImuSample out;
  const double accel_scale = kStandardGravity / accel_lsb_per_g(accel_range);
  const double gyro_scale = kDegToRad / gyro_lsb_per_dps(gyro_range);
  for (int i = 0; i < 3; ++i) {
    out.accel_mps2[i] = raw.accel[static_cast<std::size_t>(i)] * accel_scale;
    out.gyro_radps[i] = raw.gyro[static_cast<std::size_t>(i)] * gyro_scale;
    out.accel_saturated = out.accel_saturated || at_limit(raw.accel[static_cast<std::size_t>(i)]);
    out.gyro_saturated = out.gyro_saturated || at_limit(raw.gyro[static_cast<std::size_t>(i)]);
  }
  out.temperature_c = temperature_from_raw(raw.temperature);
  return out;
}

namespace {
std::int16_t to_count(double value) {
  const double rounded = std::nearbyint(value);
  return static_cast<std::int16_t>(std::clamp(rounded, -32768.0, 32767.0));
}
}  // namespace

RawImu quantize(const ImuSample& analog, AccelRange accel_range, GyroRange gyro_range) {
  RawImu raw;
  const double accel_counts = accel_lsb_per_g(accel_range) / kStandardGravity;
  const double gyro_counts = gyro_lsb_per_dps(gyro_range) * kRadToDeg;
  for (std::size_t i = 0; i < 3; ++i) {
    raw.accel[i] = to_count(analog.accel_mps2[static_cast<Eigen::Index>(i)] * accel_counts);
    raw.gyro[i] = to_count(analog.gyro_radps[static_cast<Eigen::Index>(i)] * gyro_counts);
  }
  raw.temperature = to_count((analog.temperature_c - 36.53) * 340.0);
  return raw;
}

}  // namespace omega
