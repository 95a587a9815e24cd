// The FIFO: the fake chip's register semantics (RM 4.6, 4.30, 4.31) driven by
// raw bus access, then the driver's drain against it: every sample once and
// in order, overflow, a lost frame boundary, failed transfers, a chip that
// stops sampling, and the FSYNC tag carried in the frames.
#include <gtest/gtest.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mpu9150/mpu9150_registers.hpp"
#include "mpu9150_test_support.hpp"

namespace omega {
namespace {

namespace reg = mpu9150;

/// The ramp of the driver tests, counting the instants it is asked for.
class CountingRamp final : public ImuSignalSource {
 public:
  ImuSample sample(MonoNs t) override {
    ++calls;
    return ramp_.sample(t);
  }
  std::uint64_t calls = 0;

 private:
  test::RampSource ramp_;
};

/// The fake chip at 1 kHz, its FIFO read by hand.
struct FifoBench : test::RegisterBench<CountingRamp> {
  FifoBench() : RegisterBench(CountingRamp{}) {}
  std::size_t count() {
    std::array<std::uint8_t, 2> b{};
    EXPECT_EQ(bus.read_block(0x68, reg::kRegFifoCountH, b), I2cStatus::kOk);
    return (static_cast<std::size_t>(b[0]) << 8) | b[1];
  }
  /// Awake at 1 kHz (DLPF on, SMPLRT_DIV 0) with FIFO_EN = `fifo_en`.
  void start(std::uint8_t fifo_en) {
    set(reg::kRegConfig, 0x01);
    set(reg::kRegSmplrtDiv, 0x00);
    set(reg::kRegIntEnable, reg::kIntFifoOflow);
    set(reg::kRegFifoEn, fifo_en);
    set(reg::kRegUserCtrl, reg::kUserCtrlFifoEn);
    set(reg::kRegPwrMgmt1, reg::kClkselPllGyroX);
  }
};

constexpr std::uint8_t kAccelTempGyro =
    reg::kFifoEnAccel | reg::kFifoEnTemp | reg::kFifoEnXg | reg::kFifoEnYg | reg::kFifoEnZg;

TEST(FakeMpu9150Fifo, EachSampleAppendsTheSelectedRegistersInRegisterOrder) {
  FifoBench b;
  b.start(kAccelTempGyro);
  b.clock.advance(10'500'000);
  ASSERT_EQ(b.chip.samples_taken(), 10u);
  EXPECT_EQ(b.count(), 10u * 14u);
  // The newest frame is what the data registers hold now; read the nine
  // before it, then compare it with ACCEL_XOUT_H..GYRO_ZOUT_L.
  std::array<std::uint8_t, 14> frame{};
  for (int i = 0; i < 10; ++i)
    ASSERT_EQ(b.bus.read_block(0x68, reg::kRegFifoRw, frame), I2cStatus::kOk);
  std::array<std::uint8_t, 14> registers{};
  ASSERT_EQ(b.bus.read_block(0x68, reg::kRegAccelXoutH, registers), I2cStatus::kOk);
  EXPECT_EQ(frame, registers);
  EXPECT_EQ(b.count(), 0u);

  // Accelerometer only: 6-byte frames.
  b.set(reg::kRegFifoEn, reg::kFifoEnAccel);
  b.clock.advance(3'000'000);
  EXPECT_EQ(b.count(), 3u * 6u);
}

TEST(FakeMpu9150Fifo, TheCountIsLatchedByItsHighByteAndTheDataPopOnce) {
  FifoBench b;
  b.start(reg::kFifoEnAccel);
  b.clock.advance(2'500'000);  // two samples: 12 bytes
  EXPECT_EQ(b.get(reg::kRegFifoCountH), 0u);
  EXPECT_EQ(b.get(reg::kRegFifoCountL), 12u);
  b.clock.advance(1'000'000);
  // FIFO_COUNT_L alone keeps the old latch (RM 4.30).
  EXPECT_EQ(b.get(reg::kRegFifoCountL), 12u);
  EXPECT_EQ(b.count(), 18u);
  std::array<std::uint8_t, 18> all{};
  ASSERT_EQ(b.bus.read_block(0x68, reg::kRegFifoRw, all), I2cStatus::kOk);
  EXPECT_EQ(b.count(), 0u);
  // Empty: FIFO_R_W repeats the last byte read (RM 4.31).
  EXPECT_EQ(b.get(reg::kRegFifoRw), all.back());
  EXPECT_EQ(b.get(reg::kRegFifoRw), all.back());
  EXPECT_EQ(b.count(), 0u);
}

TEST(FakeMpu9150Fifo, AFullFifoDropsItsOldestBytesAndSaysSo) {
  FifoBench b;
  b.start(kAccelTempGyro);
  b.clock.advance(73'500'000);  // 73 frames: 1,022 bytes, not yet full
  EXPECT_EQ(b.count(), 1022u);
  EXPECT_EQ(b.chip.fifo_overflows(), 0u);
  EXPECT_EQ(b.get(reg::kRegIntStatus) & reg::kIntFifoOflow, 0);
  b.clock.advance(1'000'000);
  EXPECT_EQ(b.count(), reg::kFifoBytes);  // 1,024: no longer whole frames
  EXPECT_EQ(b.chip.fifo_overflows(), 1u);
  EXPECT_NE(b.get(reg::kRegIntStatus) & reg::kIntFifoOflow, 0);
  EXPECT_EQ(b.get(reg::kRegIntStatus) & reg::kIntFifoOflow, 0);  // cleared by the read

  b.set(reg::kRegUserCtrl, reg::kUserCtrlFifoEn | reg::kUserCtrlFifoReset);
  EXPECT_EQ(b.count(), 0u);
  EXPECT_EQ(b.get(reg::kRegUserCtrl), reg::kUserCtrlFifoEn);  // FIFO_RESET clears itself
  b.clock.advance(1'000'000);
  EXPECT_EQ(b.count(), 14u);
}

TEST(FakeMpu9150Fifo, LongUnobservedGapsLeaveTheNewestKilobyte) {
  FifoBench b;
  b.start(reg::kFifoEnAccel);
  b.clock.advance(60LL * 1'000'000'000);  // a minute nobody read
  EXPECT_EQ(b.count(), reg::kFifoBytes);
  EXPECT_GT(b.chip.fifo_overflows(), 0u);
  EXPECT_LE(b.source.calls, reg::kFifoBytes / 6 + 2) << "only the readable samples are computed";
}

TEST(FakeMpu9150Fifo, ADeviceResetEmptiesAndStopsIt) {
  FifoBench b;
  b.start(reg::kFifoEnAccel);
  b.clock.advance(5'000'000);
  EXPECT_GT(b.count(), 0u);
  b.chip.brown_out();
  EXPECT_EQ(b.count(), 0u);
  b.clock.advance(5'000'000);
  EXPECT_EQ(b.count(), 0u);
}

/// 1 kHz, accelerometer and temperature into the FIFO, the FSYNC latch in
/// TEMP_OUT_L bit 0; sampling from now.
void start_accel_temp_with_fsync_tag(FifoBench& b) {
  b.set(reg::kRegConfig, static_cast<std::uint8_t>((reg::kExtSyncTempOutL << 3) | 0x01));
  b.set(reg::kRegSmplrtDiv, 0x00);
  b.set(reg::kRegFifoEn, reg::kFifoEnAccel | reg::kFifoEnTemp);
  b.set(reg::kRegUserCtrl, reg::kUserCtrlFifoEn);
  b.set(reg::kRegPwrMgmt1, reg::kClkselPllGyroX);
}

TEST(FakeMpu9150Fifo, TheFsyncTagTravelsInTheFrameOfTheSampleAfterTheStrobe) {
  FifoBench b;
  start_accel_temp_with_fsync_tag(b);
  b.clock.advance(3'300'000);  // samples at 1, 2, 3 ms
  b.chip.set_fsync_level(true);
  b.clock.advance(100'000);
  b.chip.set_fsync_level(false);
  b.clock.advance(3'000'000);  // samples at 4 (tagged), 5, 6 ms
  ASSERT_EQ(b.count(), 6u * 8u);
  std::array<std::uint8_t, 8> frame{};
  for (int i = 0; i < 6; ++i) {
    ASSERT_EQ(b.bus.read_block(0x68, reg::kRegFifoRw, frame), I2cStatus::kOk);
    EXPECT_EQ(frame[7] & 1, i == 3 ? 1 : 0) << "frame " << i;  // TEMP_OUT_L bit 0
  }
}

TEST(FakeMpu9150Fifo, APwmOnFsyncTagsWhatItDidSinceTheSampleBefore) {
  FifoBench b;
  start_accel_temp_with_fsync_tag(b);
  // Samples every 1 ms from the PWR_MGMT_1 write; rising edges at 0.5 ms
  // past each 4 ms, high 100 us (a pulse between two samples), then high
  // 2.2 ms from 16.5 ms on (a pulse two samples see high).
  const MonoNs t0 = b.clock.now();
  b.chip.drive_fsync(
      PwmWaveform{.first_rise_ns = t0 + 500'000, .period_ns = 4'000'000, .high_ns = 100'000});
  b.chip.set_fsync_level(true);  // ignored: the PWM drives the pin
  b.clock.advance(12'300'000);   // samples at 1..12 ms
  ASSERT_EQ(b.count(), 12u * 8u);
  std::array<std::uint8_t, 8> frame{};
  for (int i = 1; i <= 12; ++i) {
    ASSERT_EQ(b.bus.read_block(0x68, reg::kRegFifoRw, frame), I2cStatus::kOk);
    // Edges at 0.5, 4.5, 8.5 ms: the samples at 1, 5, 9 ms carry them.
    EXPECT_EQ(frame[7] & 1, i % 4 == 1 ? 1 : 0) << "sample at " << i << " ms";
  }
  b.chip.drive_fsync(
      PwmWaveform{.first_rise_ns = t0 + 12'500'000, .period_ns = 8'000'000, .high_ns = 2'200'000});
  b.clock.advance(4'000'000);  // samples at 13..16 ms: high over 12.5-14.7 ms
  ASSERT_EQ(b.count(), 4u * 8u);
  for (int i = 13; i <= 16; ++i) {
    ASSERT_EQ(b.bus.read_block(0x68, reg::kRegFifoRw, frame), I2cStatus::kOk);
    // The edge (13 ms), the pin high at the sample before (14 ms: high at
    // 13 ms; 15 ms: high at 14 ms), low by 15 ms.
    EXPECT_EQ(frame[7] & 1, i <= 15 ? 1 : 0) << "sample at " << i << " ms";
  }
}

// ------------------------------------------------------------------ driver

/// A driver in FIFO mode at 1 kHz on a timed 400 kHz bus.
struct DrainRig {
  explicit DrainRig(bool long_reads = true) {
    config.fifo = true;
    config.dlpf_cfg = 2;
    config.sample_rate_div = 0;  // 1 kHz
    bus.set_long_reads(long_reads);
    bus.attach(config.address, chip);
    imu = std::make_unique<Mpu9150>(bus, clock, config);
  }
  /// Drains, then services, every `period_ns` for `duration_ns`, as a reader
  /// thread does; keeps every frame and every drain's status.
  void drain_for(MonoNs duration_ns, MonoNs period_ns = 5'000'000) {
    const MonoNs end = clock.now() + duration_ns;
    std::array<SensorRead, 128> out{};
    while (clock.now() < end) {
      const MonoNs start = clock.now();
      const FifoDrain d = imu->read_fifo(out);
      drains.push_back(d);
      for (std::size_t i = 0; i < d.frames; ++i) frames.push_back(out[i]);
      imu->service();
      clock.sleep_until(start + period_ns);
    }
  }
  [[nodiscard]] std::size_t count(FifoDrainStatus s) const {
    std::size_t n = 0;
    for (const FifoDrain& d : drains) n += d.status == s ? 1 : 0;
    return n;
  }
  /// The status of the first drain that brought frames.
  [[nodiscard]] FifoDrainStatus first_with_frames() const {
    for (const FifoDrain& d : drains) {
      if (d.frames > 0) return d.status;
    }
    return FifoDrainStatus::kNotReady;
  }
  [[nodiscard]] std::vector<SensorRead> frames_from(std::size_t first) const {
    return {frames.begin() + static_cast<std::ptrdiff_t>(first), frames.end()};
  }
  Mpu9150Config config;
  ManualClock clock;
  FakeI2cBus bus{clock, FakeBusTiming::fast_mode(), "/dev/i2c-1"};
  test::RampSource source;
  FakeMpu9150 chip{clock, &source, {}};
  std::unique_ptr<Mpu9150> imu;
  std::vector<SensorRead> frames;
  std::vector<FifoDrain> drains;
};

/// The ramp moves accel x by 12 m/s^2 per second: 10.02 counts at 4 g per
/// 1 ms sample. Consecutive frames one sample apart differ by 10 or 11.
void expect_consecutive_samples(const std::vector<SensorRead>& frames) {
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const int step = frames[i].raw.accel[0] - frames[i - 1].raw.accel[0];
    ASSERT_TRUE(step == 10 || step == 11) << "frame " << i << " steps " << step;
  }
}

TEST(Mpu9150Fifo, ThePlanSelectsTheFramesAndChecksTheFifoStaysOn) {
  Mpu9150Config c;
  c.fifo = true;
  const Mpu9150Plan plan = plan_configuration(c);
  EXPECT_EQ(plan.fifo_frame_bytes, 14u);
  bool fifo_en_written = false;
  for (const RegisterWrite& w : plan.write_list()) {
    if (w.reg == reg::kRegFifoEn) {
      fifo_en_written = true;
      EXPECT_EQ(w.value, kAccelTempGyro);
    }
    if (w.reg == reg::kRegUserCtrl) {
      EXPECT_EQ(w.value, reg::kUserCtrlFifoEn);
    }
  }
  EXPECT_TRUE(fifo_en_written);
  bool user_ctrl_checked = false;
  for (const RegisterCheck& check : plan.check_list()) {
    if (check.reg != reg::kRegUserCtrl) continue;
    user_ctrl_checked = true;
    EXPECT_TRUE(check.matches(reg::kUserCtrlFifoEn));
    EXPECT_FALSE(check.matches(0x00)) << "a chip whose FIFO went off must fail the check";
  }
  EXPECT_TRUE(user_ctrl_checked);

  c.read_gyro = false;
  EXPECT_EQ(plan_configuration(c).fifo_frame_bytes, 8u);
  c.magnetometer = true;
  EXPECT_EQ(plan_configuration(c).fifo_frame_bytes, 22u);
  c.data_ready_check = true;
  EXPECT_NE(validate(c).find("data_ready_check"), std::string::npos);
}

TEST(Mpu9150Fifo, EverySampleIsDrainedOnceAndInOrderWithLongReads) {
  DrainRig rig;
  ASSERT_TRUE(rig.imu->bring_up().ok());
  const std::uint64_t taken_before = rig.chip.samples_taken();
  rig.drain_for(1'000'000'000);
  EXPECT_EQ(rig.first_with_frames(), FifoDrainStatus::kRestarted);
  EXPECT_EQ(rig.count(FifoDrainStatus::kOk), rig.drains.size() - 1);
  expect_consecutive_samples(rig.frames);
  // All but the frames still queued at the end: at most one drain's worth.
  const std::uint64_t taken = rig.chip.samples_taken() - taken_before;
  EXPECT_LE(rig.frames.size(), taken);
  EXPECT_GE(rig.frames.size() + 6, taken);
  EXPECT_EQ(rig.imu->counters().fifo_frames, rig.frames.size());
  // One count read and one plain I2C read per drain that found frames.
  EXPECT_GE(rig.bus.counters().long_reads, rig.drains.size() - 2);
  EXPECT_EQ(rig.imu->counters().fifo_overflows, 0u);
}

TEST(Mpu9150Fifo, AnSmbusOnlyAdapterDrainsInBlocksOfWholeFrames) {
  DrainRig rig(/*long_reads=*/false);
  ASSERT_TRUE(rig.imu->bring_up().ok());
  rig.bus.enable_log(true);
  rig.drain_for(200'000'000);
  expect_consecutive_samples(rig.frames);
  EXPECT_GT(rig.frames.size(), 190u);
  EXPECT_EQ(rig.bus.counters().long_reads, 0u);
  std::size_t data_reads = 0;
  for (const FakeTransfer& t : rig.bus.log()) {
    if (t.kind != FakeTransferKind::kReadBlock || t.reg != reg::kRegFifoRw) continue;
    ++data_reads;
    EXPECT_EQ(t.length % 14, 0) << "a block of " << t.length << " bytes splits a frame";
    EXPECT_LE(t.length, kI2cMaxBlock);
  }
  EXPECT_GE(data_reads, rig.frames.size() / 2);
}

TEST(Mpu9150Fifo, AStallShorterThanTheFifoLosesNothingALongerOneIsAnOverflow) {
  DrainRig rig;
  ASSERT_TRUE(rig.imu->bring_up().ok());
  rig.drain_for(20'000'000);
  // 1,024 bytes of 14-byte frames at 1 kHz hold 73 ms; up to 5 ms were
  // queued when the stall began.
  rig.clock.advance(60'000'000);
  rig.drain_for(20'000'000);
  EXPECT_EQ(rig.count(FifoDrainStatus::kOverflow), 0u);
  expect_consecutive_samples(rig.frames);

  rig.clock.advance(80'000'000);
  const std::size_t before = rig.frames.size();
  rig.drain_for(20'000'000);
  EXPECT_EQ(rig.count(FifoDrainStatus::kOverflow), 1u);
  EXPECT_EQ(rig.count(FifoDrainStatus::kRestarted), 2u) << "the stream starts again after it";
  EXPECT_EQ(rig.imu->counters().fifo_overflows, 1u);
  EXPECT_NE(std::string(rig.imu->last_error()).find("overflowed"), std::string::npos);
  const std::vector<SensorRead> after = rig.frames_from(before);
  EXPECT_GT(after.size(), 10u);
  expect_consecutive_samples(after);
}

TEST(Mpu9150Fifo, CountedFramesAreReadInTurnsWithoutCountingAgain) {
  DrainRig rig;
  ASSERT_TRUE(rig.imu->bring_up().ok());
  rig.drain_for(20'000'000);
  rig.clock.advance(10'000'000);
  rig.bus.enable_log(true);
  std::array<SensorRead, 2> turn{};
  std::vector<SensorRead> frames = rig.frames;
  const FifoDrain first = rig.imu->read_fifo(turn);
  ASSERT_EQ(first.frames, 2u);
  ASSERT_GE(first.frames_left, 8u);
  for (std::size_t i = 0; i < first.frames; ++i) frames.push_back(turn[i]);
  std::size_t left = first.frames_left;
  while (left > 0) {
    const FifoDrain d = rig.imu->read_fifo_counted(turn);
    EXPECT_EQ(d.count_read_ns, first.count_read_ns) << "the turns' frames are the count's";
    EXPECT_EQ(d.frames, std::min<std::size_t>(2, left));
    EXPECT_EQ(d.frames_left, left - d.frames);
    for (std::size_t i = 0; i < d.frames; ++i) frames.push_back(turn[i]);
    left = d.frames_left;
  }
  EXPECT_EQ(rig.imu->read_fifo_counted(turn).frames, 0u) << "nothing counted is left";
  expect_consecutive_samples(frames);
  std::size_t count_reads = 0;
  for (const FakeTransfer& t : rig.bus.log()) count_reads += t.reg == reg::kRegFifoCountH ? 1 : 0;
  EXPECT_EQ(count_reads, 1u);
}

TEST(Mpu9150Fifo, AReaderHeldUpUntilTheFifoCouldHaveFilledCountsAgain) {
  // A full FIFO drops its oldest bytes one at a time: frames counted before
  // would be read across frame boundaries. The driver counts again instead
  // and finds the overflow.
  DrainRig rig;
  ASSERT_TRUE(rig.imu->bring_up().ok());
  rig.drain_for(20'000'000);
  rig.clock.advance(10'000'000);
  std::array<SensorRead, 2> turn{};
  ASSERT_GT(rig.imu->read_fifo(turn).frames_left, 0u);
  rig.clock.advance(80'000'000);  // 1,024 bytes of 14-byte frames hold 73 ms
  const FifoDrain d = rig.imu->read_fifo_counted(turn);
  EXPECT_EQ(d.status, FifoDrainStatus::kOverflow);
  EXPECT_EQ(d.frames, 0u);
  EXPECT_NE(std::string(rig.imu->last_error()).find("overflowed"), std::string::npos);
}

TEST(Mpu9150Fifo, ACountOfPartFramesResetsTheFifo) {
  DrainRig rig;
  ASSERT_TRUE(rig.imu->bring_up().ok());
  rig.drain_for(10'000'000);
  // A stray byte written into the FIFO: the frame boundary is lost.
  ASSERT_EQ(rig.bus.write_byte(rig.config.address, reg::kRegFifoRw, 0x5A), I2cStatus::kOk);
  const std::size_t before = rig.frames.size();
  rig.drain_for(20'000'000);
  EXPECT_EQ(rig.count(FifoDrainStatus::kMisaligned), 1u);
  EXPECT_EQ(rig.imu->counters().fifo_misaligned, 1u);
  EXPECT_EQ(rig.count(FifoDrainStatus::kRestarted), 2u);
  EXPECT_EQ(rig.drains.back().status, FifoDrainStatus::kOk);
  expect_consecutive_samples(rig.frames_from(before));
}

TEST(Mpu9150Fifo, AFailedCountReadKeepsTheStreamAFailedDataReadRestartsIt) {
  DrainRig rig;
  ASSERT_TRUE(rig.imu->bring_up().ok());
  rig.drain_for(10'000'000);
  // The next transfer is the count read: nothing was popped, nothing lost.
  rig.bus.nack_mid_transfer(rig.config.address, 1);
  rig.drain_for(10'000'000);
  EXPECT_EQ(rig.count(FifoDrainStatus::kFailed), 1u);
  EXPECT_EQ(rig.count(FifoDrainStatus::kRestarted), 1u);
  expect_consecutive_samples(rig.frames);

  // The data read fails: how much it popped is unknown, so the stream
  // starts again after a reset, and no frame of the failed read is used.
  rig.bus.nack_register(rig.config.address, reg::kRegFifoRw, 1);
  const std::size_t before = rig.frames.size();
  rig.drain_for(20'000'000);
  EXPECT_EQ(rig.count(FifoDrainStatus::kFailed), 2u);
  EXPECT_EQ(rig.count(FifoDrainStatus::kRestarted), 2u);
  const std::vector<SensorRead> after = rig.frames_from(before);
  ASSERT_FALSE(after.empty());
  expect_consecutive_samples(after);
  EXPECT_GT(after.front().raw.accel[0] - rig.frames[before - 1].raw.accel[0], 11)
      << "the samples queued at the failure are dropped with the reset";
  EXPECT_EQ(rig.imu->counters().fifo_resets, 2u);
}

TEST(Mpu9150Fifo, AChipThatStopsSamplingIsFoundAndBroughtBack) {
  DrainRig rig;
  ASSERT_TRUE(rig.imu->bring_up().ok());
  rig.drain_for(20'000'000);
  rig.chip.brown_out();  // SLEEP set, FIFO off and empty
  rig.drain_for(1'000'000'000);
  EXPECT_GE(rig.count(FifoDrainStatus::kNotFilling) + rig.imu->counters().bad_registers, 1u);
  EXPECT_EQ(rig.imu->counters().recoveries, 1u);
  EXPECT_EQ(rig.imu->state(), Mpu9150State::kRunning);
  EXPECT_EQ(rig.count(FifoDrainStatus::kRestarted), 2u);
  EXPECT_EQ(rig.drains.back().status, FifoDrainStatus::kOk);
  EXPECT_GT(rig.drains.back().frames, 0u);
}

TEST(Mpu9150Fifo, AnEmptyFifoIsNotFillingOnceItShouldHaveFilled) {
  DrainRig rig;
  ASSERT_TRUE(rig.imu->bring_up().ok());
  rig.drain_for(20'000'000);
  // The chip's FIFO switched off behind the driver's back (the register
  // check would find it later; the empty FIFO says so first).
  ASSERT_EQ(rig.bus.write_byte(rig.config.address, reg::kRegUserCtrl, 0x00), I2cStatus::kOk);
  std::array<SensorRead, 128> out{};
  (void)rig.imu->read_fifo(out);  // what was queued
  rig.clock.advance(40'000'000);
  EXPECT_EQ(rig.imu->read_fifo(out).status, FifoDrainStatus::kOk);
  rig.clock.advance(20'000'000);
  EXPECT_EQ(rig.imu->read_fifo(out).status, FifoDrainStatus::kNotFilling);
  EXPECT_NE(std::string(rig.imu->last_error()).find("stayed empty"), std::string::npos);
  EXPECT_NE(rig.imu->state(), Mpu9150State::kRunning);
}

TEST(Mpu9150Fifo, TheFsyncTagMarksTheFirstSampleAfterTheStrobe) {
  DrainRig rig;
  ASSERT_TRUE(rig.imu->bring_up().ok());
  rig.drain_for(10'000'000);
  const MonoNs strobe = rig.chip.last_sample_ns() + 300'000;  // 0.3 ms after a sample
  rig.clock.sleep_until(strobe);
  rig.chip.set_fsync_level(true);
  rig.clock.advance(50'000);
  rig.chip.set_fsync_level(false);
  rig.drain_for(10'000'000);
  std::size_t tagged = 0;
  for (const SensorRead& f : rig.frames) {
    if (f.fsync_tag == 0) continue;
    ++tagged;
    // The ramp tells the frame's instant: accel x is 12 m/s^2 per second.
    const double t_s = f.raw.accel[0] * (kStandardGravity / 8192.0) / 12.0;
    const double after_strobe_s = t_s - static_cast<double>(strobe) * 1e-9;
    EXPECT_GT(after_strobe_s, -0.1e-3);
    EXPECT_LT(after_strobe_s, 0.8e-3) << "the sample 0.7 ms after the strobe carries it";
  }
  EXPECT_EQ(tagged, 1u);
}

}  // namespace
}  // namespace omega
