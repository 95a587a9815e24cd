// The sample path: one block read converted to SI with the raw counts kept,
// the FSYNC tag, timing of the read, and the chips' sample clocks.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "mpu9150_test_support.hpp"

namespace omega {
namespace {

struct SamplingRig {
  explicit SamplingRig(Mpu9150Config c = {}, FakeMpu9150Options o = {})
      : source(test::still_sample()), chip(clock, &source, o), imu(bus, clock, c) {
    bus.attach(c.address, chip);
  }
  /// Sleeps to `offset_ns` after the chip's next sample instant.
  void sleep_past_next_sample(MonoNs offset_ns = 100'000) {
    const MonoNs last = chip.last_sample_ns();
    const auto period = static_cast<MonoNs>(chip.sample_period_ns());
    MonoNs next = last + period;
    while (next <= clock.now()) next += period;
    clock.sleep_until(next + offset_ns);
  }
  ManualClock clock;
  FakeI2cBus bus{clock, FakeBusTiming::fast_mode(), "/dev/i2c-1"};
  test::ConstantSource source;
  FakeMpu9150 chip;
  Mpu9150 imu;
};

TEST(Mpu9150Sampling, BlockReadIsConvertedToSiKeepingRawCounts) {
  SamplingRig rig;
  ImuSample analog;
  analog.accel_mps2 = Vec3(1.0, -2.0, 9.80665);
  analog.gyro_radps = Vec3(0.1, -0.2, 0.3);
  analog.temperature_c = 30.0;
  rig.source.set(analog);
  ASSERT_TRUE(rig.imu.bring_up().ok());
  rig.sleep_past_next_sample();

  SensorRead read;
  const MonoNs start = rig.clock.now();
  ASSERT_EQ(rig.imu.read(read), SensorReadStatus::kOk);
  // One 14-byte block read from ACCEL_XOUT_H: 157 bits at 400 kHz.
  EXPECT_EQ(read.done_ns - start, 392'500);
  EXPECT_EQ(rig.bus.counters().block_reads, 1u);

  // By hand: 4 g is 8192 LSB/g, 500 dps is 65.5 LSB/(deg/s).
  EXPECT_EQ(read.raw.accel[0], 835);    // 1.0 / 9.80665 * 8192 = 835.35
  EXPECT_EQ(read.raw.accel[1], -1671);  // -1670.7
  EXPECT_EQ(read.raw.accel[2], 8192);
  EXPECT_EQ(read.raw.gyro[0], 375);        // 0.1 rad/s = 5.7296 deg/s * 65.5 = 375.29
  EXPECT_EQ(read.raw.gyro[1], -751);       // -750.58
  EXPECT_EQ(read.raw.gyro[2], 1126);       // 1125.9
  EXPECT_EQ(read.raw.temperature, -2220);  // (30 - 36.53) * 340 = -2220.2
  const double accel_lsb = 9.80665 / 8192.0;
  EXPECT_NEAR(read.si.accel_mps2.x(), 1.0, accel_lsb / 2);
  EXPECT_NEAR(read.si.accel_mps2.y(), -2.0, accel_lsb / 2);
  EXPECT_NEAR(read.si.accel_mps2.z(), 9.80665, accel_lsb / 2);
  const double gyro_lsb = kDegToRad / 65.5;
  EXPECT_NEAR(read.si.gyro_radps.x(), 0.1, gyro_lsb / 2);
  EXPECT_NEAR(read.si.gyro_radps.z(), 0.3, gyro_lsb / 2);
  EXPECT_NEAR(read.si.temperature_c, 30.0, 1.0 / 340.0);
  EXPECT_FALSE(read.si.accel_saturated);
  EXPECT_EQ(read.fsync_tag, 0);
}

TEST(Mpu9150Sampling, RangesChangeTheScale) {
  Mpu9150Config config;
  config.accel_range = AccelRange::k16g;
  config.gyro_range = GyroRange::k2000dps;
  SamplingRig rig(config);
  ImuSample analog = test::still_sample();
  analog.gyro_radps = Vec3(1.0, 0, 0);
  rig.source.set(analog);
  ASSERT_TRUE(rig.imu.bring_up().ok());
  rig.sleep_past_next_sample();
  SensorRead read;
  ASSERT_EQ(rig.imu.read(read), SensorReadStatus::kOk);
  EXPECT_EQ(read.raw.accel[2], 2048);
  EXPECT_EQ(read.raw.gyro[0], 940);  // 57.2958 * 16.4 = 939.65
  EXPECT_NEAR(read.si.gyro_radps.x(), 1.0, kDegToRad / 16.4 / 2);
}

TEST(Mpu9150Sampling, SaturationComesFromTheSignal) {
  SamplingRig rig;
  ImuSample analog = test::still_sample();
  analog.accel_mps2 = Vec3(100.0, -100.0, 9.8);  // beyond 4 g
  rig.source.set(analog);
  ASSERT_TRUE(rig.imu.bring_up().ok());
  rig.sleep_past_next_sample();
  SensorRead read;
  ASSERT_EQ(rig.imu.read(read), SensorReadStatus::kOk);
  EXPECT_EQ(read.raw.accel[0], 32767);
  EXPECT_EQ(read.raw.accel[1], -32768);
  EXPECT_TRUE(read.si.accel_saturated);
  EXPECT_FALSE(read.si.gyro_saturated);
}

TEST(Mpu9150Sampling, FsyncTagIsSetExactlyOnTheSampleAfterAStrobe) {
  // A noise-free constant signal repeats itself, which a real chip never
  // does: without this every read after the third would be stale.
  Mpu9150Config config;
  config.repeats_before_stale = 0;
  SamplingRig rig(config);
  ASSERT_TRUE(rig.imu.bring_up().ok());
  SensorRead read;
  // A few untagged samples.
  for (int i = 0; i < 3; ++i) {
    rig.sleep_past_next_sample();
    ASSERT_EQ(rig.imu.read(read), SensorReadStatus::kOk);
    EXPECT_EQ(read.fsync_tag, 0);
  }
  // A 10 us strobe between two samples.
  rig.sleep_past_next_sample(500'000);
  rig.chip.set_fsync_level(true);
  rig.clock.advance(10'000);
  rig.chip.set_fsync_level(false);
  // Read before the next sample: the strobe is not in the data yet.
  ASSERT_EQ(rig.imu.read(read), SensorReadStatus::kOk);
  EXPECT_EQ(read.fsync_tag, 0);
  rig.sleep_past_next_sample();
  ASSERT_EQ(rig.imu.read(read), SensorReadStatus::kOk);
  EXPECT_EQ(read.fsync_tag, 1) << "the first sample after the strobe carries it";
  // TEMP_OUT_L's bit 0 carried the tag; the driver clears it from the value.
  EXPECT_EQ(rig.chip.peek_register(0x42) & 1, 1);
  EXPECT_EQ(read.raw.temperature & 1, 0);
  rig.sleep_past_next_sample();
  ASSERT_EQ(rig.imu.read(read), SensorReadStatus::kOk);
  EXPECT_EQ(read.fsync_tag, 0) << "and only that one";
}

TEST(Mpu9150Sampling, PinHeldHighTagsEverySample) {
  // A noise-free constant signal repeats itself, which a real chip never
  // does: without this every read after the third would be stale.
  Mpu9150Config config;
  config.repeats_before_stale = 0;
  SamplingRig rig(config);
  ASSERT_TRUE(rig.imu.bring_up().ok());
  rig.chip.set_fsync_level(true);
  SensorRead read;
  for (int i = 0; i < 5; ++i) {
    rig.sleep_past_next_sample();
    ASSERT_EQ(rig.imu.read(read), SensorReadStatus::kOk);
    EXPECT_EQ(read.fsync_tag, 1);
  }
  rig.chip.set_fsync_level(false);
  rig.sleep_past_next_sample();  // the latch still holds the high level once
  rig.sleep_past_next_sample();
  ASSERT_EQ(rig.imu.read(read), SensorReadStatus::kOk);
  EXPECT_EQ(read.fsync_tag, 0);
}

TEST(Mpu9150Sampling, TagInAnAccelChannelCostsThatChannelItsLsb) {
  Mpu9150Config config;
  config.fsync_channel = FsyncChannel::kAccelXoutL;
  SamplingRig rig(config);
  ImuSample analog = test::still_sample();
  analog.accel_mps2.x() = 835.0 / 8192.0 * 9.80665;  // odd count 835
  rig.source.set(analog);
  ASSERT_TRUE(rig.imu.bring_up().ok());
  rig.sleep_past_next_sample();
  SensorRead read;
  ASSERT_EQ(rig.imu.read(read), SensorReadStatus::kOk);
  EXPECT_EQ(read.fsync_tag, 0);
  EXPECT_EQ(read.raw.accel[0], 834);  // bit 0 replaced by the latch (0)
  rig.chip.set_fsync_level(true);
  rig.chip.set_fsync_level(false);
  rig.sleep_past_next_sample();
  ASSERT_EQ(rig.imu.read(read), SensorReadStatus::kOk);
  EXPECT_EQ(read.fsync_tag, 1);
  EXPECT_EQ(read.raw.accel[0], 834);  // the latch is not data
  // TEMP_OUT keeps all its bits when the tag lives elsewhere.
  EXPECT_EQ(read.raw.temperature, static_cast<std::int16_t>(rig.chip.peek_register(0x41) << 8 |
                                                            rig.chip.peek_register(0x42)));
}

MonoNs next_sample_after(FakeMpu9150& chip, MonoNs t) {
  const auto period = static_cast<MonoNs>(chip.sample_period_ns());
  MonoNs next = chip.last_sample_ns();
  while (next <= t) next += period;
  return next;
}

TEST(Mpu9150Sampling, MissedStrobeIsMissedByThatChipOnly) {
  ManualClock clock;
  FakeI2cBus bus(clock, FakeBusTiming::fast_mode(), "/dev/i2c-1");
  test::ConstantSource source(test::still_sample());
  FakeMpu9150 a(clock, &source, {});
  FakeMpu9150 b(clock, &source, {});
  bus.attach(0x68, a);
  bus.attach(0x69, b);
  Mpu9150Config ca;
  ca.sample_rate_div = 9;  // 100 Hz: room for both reads between samples
  Mpu9150Config cb = ca;
  cb.address = 0x69;
  Mpu9150 ia(bus, clock, ca);
  Mpu9150 ib(bus, clock, cb);
  ASSERT_TRUE(ia.bring_up().ok());
  ASSERT_TRUE(ib.bring_up().ok());
  b.miss_strobes(1);
  std::vector<int> tags_a;
  std::vector<int> tags_b;
  for (int strobe = 0; strobe < 3; ++strobe) {
    clock.advance(25'000'000);
    const MonoNs t = clock.now();
    for (FakeMpu9150* chip : {&a, &b}) chip->set_fsync_level(true);
    clock.advance(10'000);
    for (FakeMpu9150* chip : {&a, &b}) chip->set_fsync_level(false);
    const MonoNs ta = next_sample_after(a, t);
    const MonoNs tb = next_sample_after(b, t);
    ASSERT_LT(std::abs(ta - tb), 8'000'000)
        << "both reads must fit before either chip's next sample";
    clock.sleep_until(std::max(ta, tb) + 100'000);
    SensorRead ra;
    SensorRead rb;
    ASSERT_EQ(ia.read(ra), SensorReadStatus::kOk);
    ASSERT_EQ(ib.read(rb), SensorReadStatus::kOk);
    tags_a.push_back(ra.fsync_tag);
    tags_b.push_back(rb.fsync_tag);
  }
  EXPECT_EQ(tags_a, (std::vector<int>{1, 1, 1}));
  EXPECT_EQ(tags_b, (std::vector<int>{0, 1, 1}));
}

TEST(Mpu9150Sampling, SleepFreezesTheData) {
  SamplingRig rig;
  ASSERT_TRUE(rig.imu.bring_up().ok());
  const std::uint64_t before = rig.chip.samples_taken();
  rig.imu.put_to_sleep();
  rig.source.set(ImuSample{});
  rig.clock.advance(500'000'000);
  EXPECT_EQ(rig.chip.samples_taken(), before);
  std::array<std::uint8_t, 2> accel_z{};
  ASSERT_EQ(rig.bus.read_block(0x68, 0x3F, accel_z), I2cStatus::kOk);
  EXPECT_EQ(accel_z[0] << 8 | accel_z[1], 8192);  // the last sample before sleep: 1 g
}

TEST(Mpu9150Sampling, SampleRateFollowsDlplfAndDivider) {
  struct Case {
    std::uint8_t dlpf;
    std::uint8_t div;
    std::uint64_t per_second;
  };
  for (const Case c :
       {Case{1, 0, 1000}, Case{3, 4, 200}, Case{0, 0, 8000}, Case{0, 7, 1000}, Case{6, 99, 10}}) {
    Mpu9150Config config;
    config.dlpf_cfg = c.dlpf;
    config.sample_rate_div = c.div;
    SamplingRig rig(config);
    ASSERT_TRUE(rig.imu.bring_up().ok());
    const std::uint64_t n0 = rig.chip.samples_taken();
    rig.clock.advance(1'000'000'000);
    const std::uint64_t n = rig.chip.samples_taken() - n0;
    EXPECT_NEAR(static_cast<double>(n), static_cast<double>(c.per_second), 1.0)
        << "dlpf " << int(c.dlpf) << " div " << int(c.div);
    EXPECT_DOUBLE_EQ(sample_rate_hz(config), static_cast<double>(c.per_second));
    EXPECT_EQ(sample_rate_divider(c.dlpf, static_cast<int>(c.per_second)), c.div)
        << "the divider for a rate is the one that gives it";
  }
}

TEST(Mpu9150Sampling, ARateNoDividerGivesHasNone) {
  EXPECT_EQ(sample_rate_divider(1, 300), std::nullopt) << "1000 / 300 is not whole";
  EXPECT_EQ(sample_rate_divider(1, 2), std::nullopt) << "SMPLRT_DIV 499 does not fit 8 bits";
  EXPECT_EQ(sample_rate_divider(1, 0), std::nullopt);
  EXPECT_EQ(sample_rate_divider(0, 4000), std::uint8_t{1}) << "8 kHz with the DLPF off";
  EXPECT_EQ(sample_rate_divider(1, 4000), std::nullopt) << "more than the 1 kHz output rate";
  EXPECT_DOUBLE_EQ(accel_bandwidth_hz(1), 184.0);
  EXPECT_DOUBLE_EQ(gyro_bandwidth_hz(3), 42.0);
}

TEST(Mpu9150Names, EachTableNamesEveryValueOnceBothWays) {
  for (const auto& entry : kClockSourceNames) {
    EXPECT_EQ(to_string(entry.value), entry.name);
    EXPECT_EQ(parse_clock_source(entry.name), entry.value);
  }
  for (const auto& entry : kFsyncChannelNames) {
    EXPECT_EQ(to_string(entry.value), entry.name);
    EXPECT_EQ(parse_fsync_channel(entry.name), entry.value);
  }
  EXPECT_EQ(parse_clock_source("external-19m"), std::nullopt) << "one spelling in the driver";
  EXPECT_EQ(to_string(static_cast<ClockSource>(6)), "?") << "CLKSEL 6 is reserved";
}

TEST(Mpu9150Sampling, TwoChipsFiftyPpmApartDriftByTheExpectedSamples) {
  ManualClock clock;
  FakeI2cBus bus(clock, FakeBusTiming::fast_mode(), "/dev/i2c-1");
  test::ConstantSource source(test::still_sample());
  FakeMpu9150 fast(clock, &source,
                   test::chip_options([](FakeMpu9150Options& o) { o.clock_error_ppm = +50.0; }));
  FakeMpu9150 slow(clock, &source,
                   test::chip_options([](FakeMpu9150Options& o) { o.clock_error_ppm = -50.0; }));
  bus.attach(0x68, fast);
  bus.attach(0x69, slow);
  Mpu9150Config config;
  config.dlpf_cfg = 1;
  config.sample_rate_div = 0;  // 1 kHz
  Mpu9150Config config_b = config;
  config_b.address = 0x69;
  Mpu9150 a(bus, clock, config);
  Mpu9150 b(bus, clock, config_b);
  ASSERT_TRUE(a.bring_up().ok());
  ASSERT_TRUE(b.bring_up().ok());
  EXPECT_NEAR(fast.sample_period_ns(), 1e6 / 1.00005, 1e-6);
  EXPECT_NEAR(slow.sample_period_ns(), 1e6 / 0.99995, 1e-6);

  const std::uint64_t fast0 = fast.samples_taken();
  const std::uint64_t slow0 = slow.samples_taken();
  // 100 s, looked at every 100 ms as a slow reader would.
  for (int i = 0; i < 1000; ++i) {
    clock.advance(100'000'000);
    (void)fast.samples_taken();
    (void)slow.samples_taken();
  }
  const auto n_fast = static_cast<double>(fast.samples_taken() - fast0);
  const auto n_slow = static_cast<double>(slow.samples_taken() - slow0);
  // 1000 Hz * 100 s * (1 +- 50e-6): 100005 and 99995, 10 samples apart.
  EXPECT_NEAR(n_fast, 100005.0, 1.0);
  EXPECT_NEAR(n_slow, 99995.0, 1.0);
  EXPECT_NEAR(n_fast - n_slow, 10.0, 1.0);
}

TEST(Mpu9150Sampling, SharedClkinCrystalKeepsTwoChipsTogether) {
  ManualClock clock;
  FakeI2cBus bus(clock, FakeBusTiming::instant(), "/dev/i2c-1");
  // Their own oscillators are 100 ppm apart, but both run from one 32.768 kHz CLKIN.
  FakeMpu9150 a(clock, nullptr, test::chip_options([](FakeMpu9150Options& o) {
                  o.clock_error_ppm = 50.0;
                  o.clkin_error_ppm = 20.0;
                }));
  FakeMpu9150 b(clock, nullptr, test::chip_options([](FakeMpu9150Options& o) {
                  o.clock_error_ppm = -50.0;
                  o.clkin_error_ppm = 20.0;
                }));
  bus.attach(0x68, a);
  bus.attach(0x69, b);
  Mpu9150Config config;
  config.clock_source = ClockSource::kPllExternal32kHz;
  config.dlpf_cfg = 1;
  config.sample_rate_div = 0;
  Mpu9150Config config_b = config;
  config_b.address = 0x69;
  Mpu9150 ia(bus, clock, config);
  Mpu9150 ib(bus, clock, config_b);
  ASSERT_TRUE(ia.bring_up().ok());
  ASSERT_TRUE(ib.bring_up().ok());
  const std::uint64_t a0 = a.samples_taken();
  const std::uint64_t b0 = b.samples_taken();
  clock.advance(100'000'000'000);
  const auto na = static_cast<double>(a.samples_taken() - a0);
  const auto nb = static_cast<double>(b.samples_taken() - b0);
  EXPECT_NEAR(na, 100002.0, 1.0);  // +20 ppm
  EXPECT_NEAR(na - nb, 0.0, 1.0);
}

TEST(Mpu9150Sampling, ReadBeforeBringUpIsNotReady) {
  SamplingRig rig;
  SensorRead read;
  EXPECT_EQ(rig.imu.read(read), SensorReadStatus::kNotReady);
  EXPECT_EQ(rig.bus.counters().transfers, 0u);
}

}  // namespace
}  // namespace omega
