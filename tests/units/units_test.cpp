#include "omega/units.hpp"

#include <gtest/gtest.h>

namespace omega {
namespace {

TEST(Units, AccelCountsToSpecificForce) {
  RawImu raw;
  raw.accel = {16384, -8192, 0};
  const ImuSample s = to_si(raw, AccelRange::k2g, GyroRange::k250dps);
  EXPECT_NEAR(s.accel_mps2.x(), kStandardGravity, 1e-12);
  EXPECT_NEAR(s.accel_mps2.y(), -0.5 * kStandardGravity, 1e-12);
  EXPECT_FALSE(s.accel_saturated);

  const ImuSample s16 = to_si(raw, AccelRange::k16g, GyroRange::k250dps);
  EXPECT_NEAR(s16.accel_mps2.x(), 8.0 * kStandardGravity, 1e-12);
}

TEST(Units, GyroCountsToRadPerSecond) {
  RawImu raw;
  raw.gyro = {131, 0, -1640};
  const ImuSample s = to_si(raw, AccelRange::k2g, GyroRange::k250dps);
  EXPECT_NEAR(s.gyro_radps.x(), kDegToRad, 1e-12);
  const ImuSample s2 = to_si(raw, AccelRange::k2g, GyroRange::k2000dps);
  EXPECT_NEAR(s2.gyro_radps.z(), -100.0 * kDegToRad, 1e-12);
}

TEST(Units, TemperatureFormulaOfRegisterMap) {
  EXPECT_NEAR(temperature_from_raw(0), 36.53, 1e-12);
  EXPECT_NEAR(temperature_from_raw(-3400), 26.53, 1e-12);
}

TEST(Units, CountsAtTheLimitAreSaturated) {
  RawImu raw;
  raw.accel = {32767, 0, 0};
  raw.gyro = {0, -32768, 0};
  const ImuSample s = to_si(raw, AccelRange::k2g, GyroRange::k250dps);
  EXPECT_TRUE(s.accel_saturated);
  EXPECT_TRUE(s.gyro_saturated);
}

TEST(Units, RangesParseAndPrint) {
  EXPECT_EQ(parse_accel_range("8g"), AccelRange::k8g);
  EXPECT_FALSE(parse_accel_range("3g").has_value());
  EXPECT_EQ(parse_gyro_range("500"), GyroRange::k500dps);
  EXPECT_EQ(to_string(GyroRange::k2000dps), "2000");
  EXPECT_NEAR(accel_full_scale_mps2(AccelRange::k2g), 2.0 * kStandardGravity, 1e-9);
  EXPECT_NEAR(gyro_full_scale_radps(GyroRange::k250dps), 250.137 * kDegToRad, 1e-3);
}

}  // namespace
}  // namespace omega

namespace omega {
namespace {

TEST(Units, QuantizeRoundsAndSaturates) {
  ImuSample analog;
  analog.accel_mps2 =
      Vec3(kStandardGravity, -3.0 * kStandardGravity, 0.4 / 16384 * kStandardGravity);
  analog.gyro_radps = Vec3(kDegToRad, 0, 0);
  analog.temperature_c = 26.53;
  const RawImu raw = quantize(analog, AccelRange::k2g, GyroRange::k250dps);
  EXPECT_EQ(raw.accel[0], 16384);
  EXPECT_EQ(raw.accel[1], -32768);  // beyond -2 g: clamps as the ADC does
  EXPECT_EQ(raw.accel[2], 0);
  EXPECT_EQ(raw.gyro[0], 131);
  EXPECT_EQ(raw.temperature, -3400);
  const ImuSample back = to_si(raw, AccelRange::k2g, GyroRange::k250dps);
  EXPECT_TRUE(back.accel_saturated);
}

}  // namespace
}  // namespace omega
