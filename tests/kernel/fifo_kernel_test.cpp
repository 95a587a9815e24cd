// The FIFO path against a real kernel: the MPU-9150 driver's FIFO drains
// over i2c-dev (one plain I2C_RDWR read, and the SMBus block fallback), the
// FSYNC tag set through the GPIO character device, an overflow (omegad in
// FIFO mode is in omegad_kernel_test.cpp). The chips
// are tests/kernel/module/omega-mpu9150-sim.c: they sample on the kernel's
// monotonic clock into their FIFOs, so what is timed here is the kernel's,
// not a fake's.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <thread>
#include <vector>

#include "clock/clock.hpp"
#include "gpio/gpio_line.hpp"
#include "i2c/linux_i2c_bus.hpp"
#include "kernel_guest.hpp"
#include "mpu9150/mpu9150.hpp"
#include "mpu9150/mpu9150_registers.hpp"

namespace omega {
namespace {

namespace reg = mpu9150;
using kernel_test::fifo_bus;
using kernel_test::fifo_module_parameter;

/// Chip 1 of the module at 1 kHz: accelerometer and temperature (8-byte
/// frames, the FSYNC tag in TEMP_OUT_L), or with the gyro (14 bytes).
Mpu9150Config fifo_config(bool gyro) {
  Mpu9150Config config;
  config.address = reg::kAddressAd0Low;
  config.sample_rate_div = 0;
  config.dlpf_cfg = 1;
  config.accel_range = AccelRange::k4g;
  config.fsync_channel = FsyncChannel::kTempOutL;
  config.read_gyro = gyro;
  config.fifo = true;
  return config;
}

std::uint64_t adapter_transfers() {
  std::ifstream in(fifo_module_parameter("transfers"));
  std::uint64_t n = 0;
  in >> n;
  return n;
}

/// The module's I2C_FUNCS, set before the bus is opened (LinuxI2cBus reads them once).
void offer_plain_i2c(bool plain) {
  kernel_test::write_sysfs(fifo_module_parameter("plain_i2c"), plain ? "Y" : "N");
}

struct Drained {
  FifoDrain drain;
  std::vector<SensorRead> frames;
  std::uint64_t transfers = 0;
};

Drained drain(Mpu9150& chip) {
  Drained d;
  d.frames.resize(512);
  const std::uint64_t before = adapter_transfers();
  d.drain = chip.read_fifo(d.frames);
  d.transfers = adapter_transfers() - before;
  d.frames.resize(d.drain.frames);
  return d;
}

/// Frames a chip at 1 kHz has put in its FIFO since it was reset, some time
/// in [reset_from, reset_to], until the count was read: one a millisecond.
void expect_frames_of_the_time_passed(const Drained& d, MonoNs reset_from, MonoNs reset_to) {
  const auto ms = [](MonoNs ns) { return static_cast<double>(ns) / 1e6; };
  EXPECT_LE(static_cast<double>(d.frames.size()),
            std::ceil(ms(d.drain.count_read_ns - reset_from)));
  EXPECT_GE(static_cast<double>(d.frames.size()),
            std::floor(ms(d.drain.count_read_ns - reset_to)) - 1.0);
}

void expect_a_body_at_rest(const std::vector<SensorRead>& frames) {
  for (const SensorRead& f : frames) {
    ASSERT_EQ(f.raw.accel[2], 8192) << "1 g at 4 g full scale";
    ASSERT_EQ(std::abs(f.raw.accel[0]), 1);
    ASSERT_NEAR(f.si.temperature_c, 25.0, 0.01);
  }
}

/// Resets the chip's FIFO, waits, drains it: a fresh stream of the frames
/// of the time passed, of a body at rest.
Drained reset_wait_and_drain(Mpu9150& chip, MonotonicClock& clock, std::chrono::milliseconds wait) {
  const MonoNs reset_from = clock.now();
  EXPECT_EQ(chip.restart_fifo(), I2cStatus::kOk);
  const MonoNs reset_to = clock.now();
  std::this_thread::sleep_for(wait);
  Drained d = drain(chip);
  EXPECT_TRUE(d.drain.status == FifoDrainStatus::kRestarted ||
              d.drain.status == FifoDrainStatus::kOk)
      << to_string(d.drain.status);
  EXPECT_GE(static_cast<double>(d.frames.size()), 0.5 * static_cast<double>(wait.count()));
  expect_frames_of_the_time_passed(d, reset_from, reset_to);
  expect_a_body_at_rest(d.frames);
  return d;
}

TEST(KernelFifo, DrainsWholeFramesInOnePlainI2cRead) {
  offer_plain_i2c(true);
  LinuxI2cBus bus(fifo_bus());
  ASSERT_TRUE(bus.has_long_reads()) << "I2C_FUNCS offers I2C_FUNC_I2C";
  MonotonicClock clock;
  Mpu9150 chip(bus, clock, fifo_config(false));
  const BringUpResult up = chip.bring_up();
  ASSERT_TRUE(up.ok()) << up.message;

  const Drained d = reset_wait_and_drain(chip, clock, std::chrono::milliseconds(40));
  ASSERT_FALSE(d.frames.empty());
  // FIFO_COUNT, then every frame in one I2C_RDWR: two transfers.
  EXPECT_EQ(d.transfers, 2u);
  EXPECT_EQ(chip.counters().fifo_frames, d.frames.size());
  EXPECT_EQ(chip.counters().bad_transfers, 0u);
  EXPECT_EQ(chip.counters().fifo_overflows, 0u);

  // The next drain takes up where this one stopped: no frame lost or repeated
  // (the noise on X alternates from one sample to the next).
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const Drained next = drain(chip);
  ASSERT_EQ(next.drain.status, FifoDrainStatus::kOk) << to_string(next.drain.status);
  ASSERT_FALSE(next.frames.empty());
  EXPECT_NE(next.frames.front().raw.accel[0], d.frames.back().raw.accel[0]);
  for (std::size_t i = 1; i < next.frames.size(); ++i) {
    ASSERT_NE(next.frames[i].raw.accel[0], next.frames[i - 1].raw.accel[0]) << i;
  }
}

TEST(KernelFifo, FallsBackToSmbusBlocksOfWholeFramesWhereTheAdapterHasNoPlainI2c) {
  offer_plain_i2c(false);
  LinuxI2cBus bus(fifo_bus());
  offer_plain_i2c(true);
  ASSERT_FALSE(bus.has_long_reads());
  MonotonicClock clock;
  Mpu9150 chip(bus, clock, fifo_config(true));
  ASSERT_TRUE(chip.bring_up().ok());

  const Drained d = reset_wait_and_drain(chip, clock, std::chrono::milliseconds(30));
  // FIFO_COUNT, then blocks of two 14-byte frames (28 of SMBus's 32 bytes).
  EXPECT_EQ(d.transfers, 1 + (d.frames.size() + 1) / 2);
  for (const SensorRead& f : d.frames) ASSERT_EQ(std::abs(f.raw.gyro[0]), 1);
  EXPECT_EQ(chip.counters().bad_transfers, 0u);
}

TEST(KernelFifo, TagsTheSamplesTakenWhileTheFsyncLineWasHigh) {
  offer_plain_i2c(true);
  LinuxI2cBus bus(fifo_bus());
  MonotonicClock clock;
  Mpu9150 chip(bus, clock, fifo_config(false));
  ASSERT_TRUE(chip.bring_up().ok());
  GpioLineSpec spec;
  spec.chip = kernel_test::fifo_gpio_chip();
  spec.line = "FSYNC";
  spec.consumer = "omega-kernel-test";
  const std::unique_ptr<GpioOutputLine> fsync = open_gpio_output(spec);
  ASSERT_EQ(chip.restart_fifo(), I2cStatus::kOk);
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const MonoNs before_rise = clock.now();
  ASSERT_TRUE(fsync->set(true));
  const MonoNs after_rise = clock.now();
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const MonoNs before_fall = clock.now();
  ASSERT_TRUE(fsync->set(false));
  const MonoNs after_fall = clock.now();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));

  const Drained d = drain(chip);
  ASSERT_GE(d.frames.size(), 25u);
  std::vector<std::size_t> tagged;
  for (std::size_t i = 0; i < d.frames.size(); ++i) {
    if (d.frames[i].fsync_tag != 0) tagged.push_back(i);
  }
  ASSERT_FALSE(tagged.empty()) << "the strobe reached the chips through the GPIO line";
  EXPECT_EQ(tagged.back() - tagged.front() + 1, tagged.size()) << "one run of tagged samples";
  // A sample each millisecond the line was high: at least the time between
  // the two set calls, at most the time around them, and the one that
  // latched the rise.
  EXPECT_GE(static_cast<double>(tagged.size()),
            std::floor(static_cast<double>(before_fall - after_rise) / 1e6));
  EXPECT_LE(static_cast<double>(tagged.size()),
            std::ceil(static_cast<double>(after_fall - before_rise) / 1e6) + 1.0);
}

TEST(KernelFifo, AFifoLeftUnreadOverflowsIsReportedAndStartsAgain) {
  offer_plain_i2c(true);
  LinuxI2cBus bus(fifo_bus());
  MonotonicClock clock;
  Mpu9150 chip(bus, clock, fifo_config(true));
  ASSERT_TRUE(chip.bring_up().ok());
  ASSERT_EQ(chip.restart_fifo(), I2cStatus::kOk);
  // 72 frames of 14 bytes fill the 1 024 bytes in 72 ms.
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  const Drained full = drain(chip);
  EXPECT_EQ(full.drain.status, FifoDrainStatus::kOverflow) << to_string(full.drain.status);
  EXPECT_TRUE(full.frames.empty()) << "frames past a lost boundary are not data";
  EXPECT_EQ(chip.counters().fifo_overflows, 1u);
  EXPECT_NE(chip.last_error().find("overflowed"), std::string::npos) << chip.last_error();

  // The drain reset the FIFO after it had read the count.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const Drained after = drain(chip);
  EXPECT_EQ(after.drain.status, FifoDrainStatus::kRestarted) << to_string(after.drain.status);
  ASSERT_GE(after.frames.size(), 5u);
  expect_frames_of_the_time_passed(after, full.drain.count_read_ns, full.drain.done_ns);
  expect_a_body_at_rest(after.frames);
}

}  // namespace
}  // namespace omega
