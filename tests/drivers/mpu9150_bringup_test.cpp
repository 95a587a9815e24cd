// Bring-up of the real driver against the fake chip: the exact register
// writes, checked against values worked out by hand from the register map
// (RM-MPU-9150A-00 rev 4.2), and the errors a user sees.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "mpu9150_test_support.hpp"

namespace omega {
namespace {

using test::writes_to;

struct BringUpRig {
  explicit BringUpRig(FakeMpu9150Options options = {}, std::uint8_t at = 0x68)
      : source(test::still_sample()), chip(clock, &source, options) {
    bus.attach(at, chip);
    bus.enable_log(true);
  }
  ManualClock clock;
  FakeI2cBus bus{clock, FakeBusTiming::fast_mode(), "/dev/i2c-1"};
  test::ConstantSource source;
  FakeMpu9150 chip;
};

TEST(Mpu9150BringUp, WritesTheRegisterMapSequenceForTheDefaultConfiguration) {
  BringUpRig rig;
  Mpu9150Config config;  // 0x68, PLL X gyro, div 1, DLPF 2, 4 g, 500 dps, FSYNC in TEMP_OUT_L
  Mpu9150 imu(rig.bus, rig.clock, config);
  const BringUpResult result = imu.bring_up();
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_EQ(imu.state(), Mpu9150State::kRunning);
  EXPECT_TRUE(imu.healthy());

  const std::vector<RegisterWrite> expected = {
      {0x6B, 0x80},  // PWR_MGMT_1: DEVICE_RESET (bit 7)
      {0x6B, 0x01},  // PWR_MGMT_1: SLEEP clear, CLKSEL 1 = PLL with X gyro
      {0x6C, 0x00},  // PWR_MGMT_2: no axis in standby
      {0x19, 0x01},  // SMPLRT_DIV 1: 1 kHz / 2 = 500 Hz
      {0x1A, 0x0A},  // CONFIG: EXT_SYNC_SET 1 (TEMP_OUT_L) << 3 | DLPF_CFG 2
      {0x1B, 0x08},  // GYRO_CONFIG: FS_SEL 1 (500 dps) << 3
      {0x1C, 0x08},  // ACCEL_CONFIG: AFS_SEL 1 (4 g) << 3
      {0x37, 0x00},  // INT_PIN_CFG: active high, push-pull, 50 us pulse, no bypass
      {0x38, 0x01},  // INT_ENABLE: DATA_RDY_EN
      {0x6A, 0x00},  // USER_CTRL: FIFO and I2C master off
  };
  EXPECT_EQ(writes_to(rig.bus, 0x68), expected);

  // Reads: WHO_AM_I after the reset wait, then every configured register once.
  const auto& log = rig.bus.log();
  ASSERT_GE(log.size(), 2u);
  EXPECT_EQ(log[1].kind, FakeTransferKind::kReadByte);
  EXPECT_EQ(log[1].reg, 0x75);
  EXPECT_GE(log[1].start_ns - log[0].start_ns, 100'000'000) << "must wait 100 ms after reset";
  EXPECT_EQ(rig.bus.counters().nacks, 0u) << "the chip NACKs while resetting";
  EXPECT_EQ(rig.bus.counters().byte_reads, 1u + expected.size() - 1);

  // The chip model ended up configured, sampling at 500 Hz.
  EXPECT_EQ(rig.chip.peek_register(0x6B), 0x01);
  EXPECT_EQ(rig.chip.peek_register(0x1A), 0x0A);
  EXPECT_DOUBLE_EQ(rig.chip.sample_period_ns(), 2'000'000.0);
  EXPECT_EQ(imu.counters().resets, 1u);
  // Reset wait + verification + gyro start-up: bounded and about 160 ms.
  EXPECT_GT(rig.clock.now() - log[0].start_ns, 160'000'000);
  EXPECT_LT(rig.clock.now() - log[0].start_ns, 175'000'000);
}

TEST(Mpu9150BringUp, ConfigurationFieldsLandInTheirBits) {
  BringUpRig rig(test::chip_options([](FakeMpu9150Options& o) { o.clkin_error_ppm = 0.0; }));
  Mpu9150Config config;
  config.clock_source = ClockSource::kPllExternal32kHz;
  config.sample_rate_div = 7;
  config.dlpf_cfg = 0;
  config.accel_range = AccelRange::k16g;
  config.gyro_range = GyroRange::k2000dps;
  config.fsync_channel = FsyncChannel::kAccelZoutL;
  config.int_active_low = true;
  config.int_open_drain = true;
  config.int_latched = true;
  Mpu9150 imu(rig.bus, rig.clock, config);
  ASSERT_TRUE(imu.bring_up().ok()) << imu.last_error();
  const std::vector<RegisterWrite> expected = {
      {0x6B, 0x80}, {0x6B, 0x04},                // CLKSEL 4: PLL on external 32.768 kHz
      {0x6C, 0x00}, {0x19, 0x07}, {0x1A, 0x38},  // EXT_SYNC_SET 7 (ACCEL_ZOUT_L) << 3 | DLPF_CFG 0
      {0x1B, 0x18},                              // FS_SEL 3
      {0x1C, 0x18},                              // AFS_SEL 3
      {0x37, 0xE0},                              // INT_LEVEL | INT_OPEN | LATCH_INT_EN
      {0x38, 0x01}, {0x6A, 0x00},
  };
  EXPECT_EQ(writes_to(rig.bus, 0x68), expected);
  EXPECT_DOUBLE_EQ(rig.chip.sample_period_ns(), 1e9 / 1000.0);  // 8 kHz / 8
}

TEST(Mpu9150BringUp, SecondChipAt0x69AlsoReads0x68) {
  BringUpRig rig({}, 0x69);
  Mpu9150Config config;
  config.address = 0x69;
  Mpu9150 imu(rig.bus, rig.clock, config);
  const BringUpResult result = imu.bring_up();
  ASSERT_TRUE(result.ok()) << result.message;
  EXPECT_EQ(result.who_am_i, 0x68);  // reported on success too, for the start-up log
  EXPECT_EQ(writes_to(rig.bus, 0x69).size(), 10u);
}

TEST(Mpu9150BringUp, NoDeviceAt0x69NamesBusAddressAndWiring) {
  BringUpRig rig;  // only 0x68 is populated
  Mpu9150Config config;
  config.address = 0x69;
  Mpu9150 imu(rig.bus, rig.clock, config);
  const MonoNs start = rig.clock.now();
  const BringUpResult result = imu.bring_up();
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error, Mpu9150Error::kNoDevice);
  EXPECT_NE(result.message.find("no device at 0x69 on /dev/i2c-1 (NACK)"), std::string::npos)
      << result.message;
  EXPECT_NE(result.message.find("check AD0 is tied high on the second board"), std::string::npos)
      << result.message;
  EXPECT_NE(result.message.find("wiring"), std::string::npos);
  EXPECT_NE(result.message.find("i2cdetect -y 1"), std::string::npos) << result.message;
  EXPECT_EQ(imu.state(), Mpu9150State::kFailed);
  EXPECT_FALSE(imu.healthy());
  // Bounded: 3 attempts of 3 tries, 1 ms apart.
  EXPECT_EQ(rig.bus.transfers_to(0x69), 9u);
  EXPECT_LT(rig.clock.now() - start, 20'000'000);
  SensorRead read;
  EXPECT_EQ(imu.read(read), SensorReadStatus::kNotReady);
}

TEST(Mpu9150BringUp, WrongWhoAmINamesWhatWasRead) {
  BringUpRig rig(test::chip_options([](FakeMpu9150Options& o) { o.who_am_i = 0x71; }));
  Mpu9150 imu(rig.bus, rig.clock, Mpu9150Config{});
  const BringUpResult result = imu.bring_up();
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error, Mpu9150Error::kWrongChip);
  EXPECT_EQ(result.who_am_i, 0x71);
  EXPECT_NE(result.message.find("WHO_AM_I 0x71 at 0x68 on /dev/i2c-1: not an MPU-9150/6050"),
            std::string::npos)
      << result.message;
  EXPECT_NE(result.message.find("MPU-9250"), std::string::npos) << result.message;
  // A wrong chip does not become right by retrying.
  EXPECT_EQ(rig.chip.device_resets(), 1u);
}

TEST(Mpu9150BringUp, SlowResetIsWaitedOutWithBoundedRetries) {
  BringUpRig rig(
      test::chip_options([](FakeMpu9150Options& o) { o.reset_duration_ns = 150'000'000; }));
  Mpu9150 imu(rig.bus, rig.clock, Mpu9150Config{});
  const BringUpResult result = imu.bring_up();
  ASSERT_TRUE(result.ok()) << result.message;
  // WHO_AM_I at 100, 110, 120, 130, 140 ms is NACKed, answered at 150 ms.
  EXPECT_EQ(rig.bus.counters().nacks, 5u);
  EXPECT_EQ(imu.counters().resets, 1u);
}

TEST(Mpu9150BringUp, ChipThatNeverReturnsFromResetIsReported) {
  BringUpRig rig(
      test::chip_options([](FakeMpu9150Options& o) { o.reset_duration_ns = 10'000'000'000; }));
  Mpu9150Config config;
  config.bring_up_attempts = 1;
  Mpu9150 imu(rig.bus, rig.clock, config);
  const BringUpResult result = imu.bring_up();
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error, Mpu9150Error::kResetTimeout);
  EXPECT_NE(result.message.find("did not answer again within 200 ms of DEVICE_RESET"),
            std::string::npos)
      << result.message;
}

TEST(Mpu9150BringUp, ZerosWhileResettingAreAlsoWaitedOut) {
  BringUpRig rig(test::chip_options([](FakeMpu9150Options& o) {
    o.reset_duration_ns = 130'000'000;
    o.nack_while_resetting = false;
  }));
  Mpu9150 imu(rig.bus, rig.clock, Mpu9150Config{});
  ASSERT_TRUE(imu.bring_up().ok()) << imu.last_error();
  EXPECT_EQ(rig.bus.counters().nacks, 0u);
  EXPECT_EQ(imu.counters().resets, 1u);
}

TEST(Mpu9150BringUp, ChipStuckAnsweringZerosIsReportedWithTheHint) {
  BringUpRig rig(test::chip_options([](FakeMpu9150Options& o) { o.who_am_i = 0x00; }));
  Mpu9150 imu(rig.bus, rig.clock, Mpu9150Config{});
  const BringUpResult result = imu.bring_up();
  EXPECT_EQ(result.error, Mpu9150Error::kWrongChip);
  EXPECT_NE(result.message.find("WHO_AM_I 0x00 at 0x68"), std::string::npos) << result.message;
  EXPECT_NE(result.message.find("pull-ups"), std::string::npos) << result.message;
}

TEST(Mpu9150BringUp, InvalidConfigurationIsRejectedBeforeAnyTransfer) {
  BringUpRig rig;
  Mpu9150Config config;
  config.dlpf_cfg = 7;
  Mpu9150 imu(rig.bus, rig.clock, config);
  const BringUpResult result = imu.bring_up();
  EXPECT_EQ(result.error, Mpu9150Error::kInvalidConfig);
  EXPECT_NE(result.message.find("MPU-9150 at 0x68 on /dev/i2c-1: dlpf_cfg 7 is reserved"),
            std::string::npos)
      << result.message;
  EXPECT_EQ(rig.bus.counters().transfers, 0u);

  config = Mpu9150Config{};
  config.address = 0x6A;
  EXPECT_NE(validate(config).find("0x68 (AD0 low) or 0x69 (AD0 high)"), std::string::npos);
  config = Mpu9150Config{};
  config.read_gyro = false;
  config.fsync_channel = FsyncChannel::kGyroXoutL;
  EXPECT_NE(validate(config).find("read_gyro is false"), std::string::npos);
  config = Mpu9150Config{};
  config.magnetometer = true;
  config.dlpf_cfg = 0;  // 8 kHz: more than the auxiliary bus can read each sample
  EXPECT_NE(validate(config).find("at most 1000 Hz"), std::string::npos) << validate(config);
  EXPECT_EQ(validate(Mpu9150Config{}), "");
}

TEST(Mpu9150BringUp, MagnetometerThroughTheMasterWithAsaApplied) {
  FakeMpu9150Options options;
  options.magnetometer.asa = {0xB1, 0x80, 0x50};
  options.magnetometer.field_ut = Vec3(23.0, -4.0, -41.0);
  BringUpRig rig(options);
  Mpu9150Config config;
  config.magnetometer = true;
  Mpu9150 imu(rig.bus, rig.clock, config);
  const BringUpResult result = imu.bring_up();
  ASSERT_TRUE(result.ok()) << result.message;

  // Fuse ROM read through slave 4; ASA as programmed.
  EXPECT_EQ(imu.magnetometer_asa(), (std::array<std::uint8_t, 3>{0xB1, 0x80, 0x50}));

  // Main-bus writes, by hand from the register map: master on at 400 kHz,
  // slave-4 transactions (WIA, CNTL=0, CNTL=0x0F, ASAX..Z, CNTL=0), then
  // slave 0 reading ST1..ST2 every sample and slave 1 writing CNTL=1 every 10th.
  const std::vector<RegisterWrite> w = writes_to(rig.bus, 0x68);
  const std::vector<RegisterWrite> head(w.begin(), w.begin() + 11);
  const std::vector<RegisterWrite> expected_head = {
      {0x6B, 0x80}, {0x6B, 0x01}, {0x6C, 0x00}, {0x19, 0x01}, {0x1A, 0x0A}, {0x1B, 0x08},
      {0x1C, 0x08}, {0x37, 0x00}, {0x38, 0x01}, {0x6A, 0x20},  // USER_CTRL: I2C_MST_EN
      {0x24, 0x0D},  // I2C_MST_CTRL: I2C_MST_CLK 13 = 400 kHz
  };
  EXPECT_EQ(head, expected_head);
  const std::vector<RegisterWrite> slave4_wia = {
      {0x31, 0x8C}, {0x32, 0x00}, {0x34, 0x80}};  // read 0x0C reg WIA, enable
  EXPECT_EQ(std::vector<RegisterWrite>(w.begin() + 11, w.begin() + 14), slave4_wia);
  const std::vector<RegisterWrite> slave4_fuse = {
      {0x31, 0x0C}, {0x32, 0x0A}, {0x33, 0x0F}, {0x34, 0x80}};  // write CNTL = fuse ROM
  EXPECT_EQ(std::vector<RegisterWrite>(w.begin() + 18, w.begin() + 22), slave4_fuse);
  const std::vector<RegisterWrite> tail(w.end() - 9, w.end());
  const std::vector<RegisterWrite> expected_tail = {
      {0x25, 0x8C},  // I2C_SLV0_ADDR: read from 0x0C
      {0x26, 0x02},  // I2C_SLV0_REG: ST1
      {0x27, 0x88},  // I2C_SLV0_CTRL: enable, 8 bytes (ST1, HXL..HZH, ST2)
      {0x28, 0x0C},  // I2C_SLV1_ADDR: write to 0x0C
      {0x29, 0x0A},  // I2C_SLV1_REG: CNTL
      {0x64, 0x01},  // I2C_SLV1_DO: single measurement
      {0x2A, 0x81},  // I2C_SLV1_CTRL: enable, 1 byte
      {0x34, 0x09},  // I2C_SLV4_CTRL: I2C_MST_DLY 9 -> every 10th sample, 50 Hz at 500 Hz
      {0x67, 0x82},  // I2C_MST_DELAY_CTRL: DELAY_ES_SHADOW | SLV1_DLY_EN
  };
  EXPECT_EQ(tail, expected_tail);
  for (const RegisterWrite& x : w) {
    if (x.reg == 0x37) {
      EXPECT_EQ(x.value & 0x02, 0) << "I2C_BYPASS_EN must never be set";
    }
  }
  EXPECT_DOUBLE_EQ(imu.plan().magnetometer_rate_hz, 50.0);

  // Run 200 ms: the field comes back in uT with the sensitivity adjustment.
  test::run_cycles(imu, rig.clock, 100, 2'000'000);
  const MagSample& mag = imu.magnetometer();
  EXPECT_TRUE(mag.valid);
  // Quantisation is 0.3 uT * adjustment / 2 at worst; without ASA the X error
  // would be 23 * 0.19 = 4.4 uT and Z 41 * 0.19 = 7.7 uT.
  EXPECT_NEAR(mag.field_ut.x(), 23.0, 0.2);
  EXPECT_NEAR(mag.field_ut.y(), -4.0, 0.2);
  EXPECT_NEAR(mag.field_ut.z(), -41.0, 0.2);
  EXPECT_NE(mag.raw[2], static_cast<std::int16_t>(-41.0 / 0.3));  // raw counts are unadjusted
  // 200 ms at 50 Hz: 9 or 10 new measurements, each seen once.
  EXPECT_GE(imu.counters().mag_samples, 9u);
  EXPECT_LE(imu.counters().mag_samples, 10u);
  EXPECT_EQ(imu.counters().mag_invalid, 0u);
  EXPECT_EQ(rig.bus.counters().bypass_collisions, 0u);
  // The sample read covers the sensor registers and the 8 magnetometer bytes in one block.
  EXPECT_EQ(imu.plan().block_length, 22u);
}

TEST(Mpu9150BringUp, Mpu6050WithoutMagnetometerIsNamed) {
  BringUpRig rig(test::chip_options([](FakeMpu9150Options& o) { o.has_magnetometer = false; }));
  Mpu9150Config config;
  config.magnetometer = true;
  Mpu9150 imu(rig.bus, rig.clock, config);
  const BringUpResult result = imu.bring_up();
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error, Mpu9150Error::kNoMagnetometer);
  EXPECT_NE(result.message.find("no AK8975 answered at 0x0C on the auxiliary bus of 0x68"),
            std::string::npos)
      << result.message;
  EXPECT_NE(result.message.find("MPU-6050"), std::string::npos);
  EXPECT_NE(result.message.find("magnetometer = false"), std::string::npos);
}

TEST(Mpu9150BringUp, WrongMagnetometerIdIsNamed) {
  FakeMpu9150Options options;
  options.magnetometer.wia = 0x10;
  BringUpRig rig(options);
  Mpu9150Config config;
  config.magnetometer = true;
  Mpu9150 imu(rig.bus, rig.clock, config);
  const BringUpResult result = imu.bring_up();
  EXPECT_EQ(result.error, Mpu9150Error::kWrongMagnetometer);
  EXPECT_NE(result.message.find("AK8975 WIA 0x10 behind 0x68"), std::string::npos)
      << result.message;
}

TEST(Mpu9150BringUp, TwoChipsWithMagnetometersShareTheBusWithoutCollision) {
  ManualClock clock;
  FakeI2cBus bus(clock, FakeBusTiming::fast_mode(), "/dev/i2c-1");
  test::ConstantSource source(test::still_sample());
  FakeMpu9150Options a_options;
  a_options.magnetometer.field_ut = Vec3(10, 20, 30);
  FakeMpu9150Options b_options;
  b_options.magnetometer.field_ut = Vec3(-10, -20, -30);
  FakeMpu9150 a(clock, &source, a_options);
  FakeMpu9150 b(clock, &source, b_options);
  bus.attach(0x68, a);
  bus.attach(0x69, b);
  Mpu9150Config ca;
  ca.magnetometer = true;
  Mpu9150Config cb = ca;
  cb.address = 0x69;
  Mpu9150 ia(bus, clock, ca);
  Mpu9150 ib(bus, clock, cb);
  ASSERT_TRUE(ia.bring_up().ok()) << ia.last_error();
  ASSERT_TRUE(ib.bring_up().ok()) << ib.last_error();
  for (int i = 0; i < 100; ++i) {
    SensorRead r;
    ia.read(r);
    ib.read(r);
    ia.service();
    ib.service();
    clock.advance(2'000'000);
  }
  EXPECT_NEAR(ia.magnetometer().field_ut.z(), 30.0, 0.2);
  EXPECT_NEAR(ib.magnetometer().field_ut.z(), -30.0, 0.2);
  EXPECT_EQ(bus.counters().bypass_collisions, 0u);
  std::uint8_t v = 0;
  EXPECT_EQ(bus.read_byte(0x0C, 0x00, v), I2cStatus::kNack) << "no AK8975 on the main bus";
}

}  // namespace
}  // namespace omega
