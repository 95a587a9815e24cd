// The MPU-9150 driver's bring-up and sample reads through the kernel's
// i2c-dev, with i2c-stub as the chips' register file and omega_stub_chip
// doing what the chips do on their own (reset values, clearing DEVICE_RESET).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <numbers>

#include "clock/clock.hpp"
#include "i2c/linux_i2c_bus.hpp"
#include "kernel_guest.hpp"
#include "mpu9150/mpu9150.hpp"
#include "mpu9150/mpu9150_registers.hpp"
#include "omega/types.hpp"

namespace omega {
namespace {

namespace reg = mpu9150;
using kernel_test::i2c_bus;
using kernel_test::StubChip;

Mpu9150Config config_at(std::uint8_t address) {
  Mpu9150Config config;
  config.address = address;
  config.sample_rate_div = 19;  // 50 Hz
  config.dlpf_cfg = 1;
  config.accel_range = AccelRange::k4g;
  config.gyro_range = GyroRange::k500dps;
  config.fsync_channel = FsyncChannel::kTempOutL;
  return config;
}

std::uint8_t read_register(LinuxI2cBus& bus, std::uint8_t address, std::uint8_t r) {
  std::uint8_t value = 0;
  EXPECT_EQ(bus.read_byte(address, r, value), I2cStatus::kOk);
  return value;
}

TEST(KernelMpu9150, BringsUpBothChipsAndTheirRegistersHoldTheConfiguration) {
  StubChip chips;
  LinuxI2cBus bus(i2c_bus());
  MonotonicClock clock;
  for (const std::uint8_t address : {reg::kAddressAd0Low, reg::kAddressAd0High}) {
    Mpu9150 chip(bus, clock, config_at(address));
    const BringUpResult result = chip.bring_up();
    ASSERT_TRUE(result.ok()) << result.message;
    EXPECT_EQ(result.who_am_i, reg::kWhoAmIValue);
    EXPECT_EQ(chip.state(), Mpu9150State::kRunning);
    EXPECT_EQ(chip.counters().resets, 1u);
    EXPECT_EQ(chip.counters().bad_transfers, 0u);

    LinuxI2cBus observer(i2c_bus());  // a second open file, as i2cget would be
    EXPECT_EQ(read_register(observer, address, reg::kRegSmplrtDiv), 19);
    EXPECT_EQ(read_register(observer, address, reg::kRegConfig),
              (reg::kExtSyncTempOutL << reg::kConfigExtSyncShift) | 1);
    EXPECT_EQ(read_register(observer, address, reg::kRegAccelConfig), 1 << reg::kFullScaleShift);
    EXPECT_EQ(read_register(observer, address, reg::kRegGyroConfig), 1 << reg::kFullScaleShift);
    // Awake (SLEEP clear), clocked from the X gyro's PLL.
    EXPECT_EQ(read_register(observer, address, reg::kRegPwrMgmt1), 0x01);
    // I2C bypass stays off: two chips never put two AK8975s at 0x0C.
    EXPECT_EQ(read_register(observer, address, reg::kRegIntPinCfg) & reg::kIntPinCfgI2cBypassEn, 0);
  }
}

TEST(KernelMpu9150, ReadsASampleWithItsFsyncTagThroughTheKernel) {
  StubChip chips;
  LinuxI2cBus bus(i2c_bus());
  MonotonicClock clock;
  Mpu9150 chip(bus, clock, config_at(reg::kAddressAd0High));
  ASSERT_TRUE(chip.bring_up().ok());

  // accel (0.5 g, -0.25 g, 1 g) at 8192 LSB/g, TEMP_OUT 340 with the FSYNC
  // latch set in its bit 0, gyro (655, -655, 65) at 65.5 LSB/(deg/s).
  const std::array<std::int16_t, 7> words = {4096, -2048, 8192, 341, 655, -655, 65};
  LinuxI2cBus writer(i2c_bus());
  for (std::size_t w = 0; w < words.size(); ++w) {
    const auto word = static_cast<std::uint16_t>(words[w]);
    const auto r = static_cast<std::uint8_t>(reg::kSampleBlockFirst + 2 * w);
    ASSERT_EQ(writer.write_byte(reg::kAddressAd0High, r, static_cast<std::uint8_t>(word >> 8)),
              I2cStatus::kOk);
    ASSERT_EQ(writer.write_byte(reg::kAddressAd0High, static_cast<std::uint8_t>(r + 1),
                                static_cast<std::uint8_t>(word & 0xFF)),
              I2cStatus::kOk);
  }

  SensorRead sample;
  const SensorReadStatus status = chip.read(sample);
  ASSERT_TRUE(status == SensorReadStatus::kOk || status == SensorReadStatus::kRecovered);
  EXPECT_EQ(sample.raw.accel[0], 4096);
  EXPECT_EQ(sample.raw.accel[1], -2048);
  EXPECT_EQ(sample.raw.accel[2], 8192);
  EXPECT_EQ(sample.raw.gyro[0], 655);
  EXPECT_EQ(sample.raw.gyro[1], -655);
  EXPECT_EQ(sample.raw.gyro[2], 65);
  EXPECT_EQ(sample.fsync_tag, 1);
  EXPECT_NEAR(sample.si.accel_mps2.x(), 0.5 * kStandardGravity, 1e-9);
  EXPECT_NEAR(sample.si.accel_mps2.z(), kStandardGravity, 1e-9);
  EXPECT_NEAR(sample.si.gyro_radps.x(), 10.0 * std::numbers::pi / 180.0, 1e-3);
  EXPECT_NEAR(sample.si.temperature_c, 340.0 / 340.0 + 36.53, 0.01);
  EXPECT_GT(sample.done_ns, 0);
  EXPECT_EQ(chip.counters().reads, 1u);
}

TEST(KernelMpu9150, ARegisterFileThatIsNoMpu9150IsRefusedByName) {
  // No helper: WHO_AM_I holds what this test writes, as on a board that
  // carries an MPU-9250 instead.
  LinuxI2cBus bus(i2c_bus());
  ASSERT_EQ(bus.write_byte(reg::kAddressAd0Low, reg::kRegWhoAmI, reg::kWhoAmIMpu9250),
            I2cStatus::kOk);
  MonotonicClock clock;
  Mpu9150Config config = config_at(reg::kAddressAd0Low);
  config.bring_up_attempts = 1;
  Mpu9150 chip(bus, clock, config);
  const BringUpResult result = chip.bring_up();
  EXPECT_EQ(result.error, Mpu9150Error::kWrongChip);
  EXPECT_EQ(result.who_am_i, reg::kWhoAmIMpu9250);
  EXPECT_NE(result.message.find("MPU-9250"), std::string::npos) << result.message;
}

}  // namespace
}  // namespace omega
