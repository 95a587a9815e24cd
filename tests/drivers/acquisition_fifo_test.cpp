// FIFO acquisition on the whole simulated chain: the gpio-out trigger strobes
// two FakeMpu9150s whose clocks are 1 % fast and 1 % slow, the Mpu9150
// drivers drain their FIFOs over a timed 400 kHz FakeI2cBus every 5 ms, and
// the core's aligner pairs them, all on a ManualClock.
//
// Each chip's accelerometer x counts the time in microseconds, so a pair's
// two values tell the instants they describe: the skew is measured against
// the chips' truth, not against the aligner's own estimate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "acquisition/fifo_acquisition.hpp"
#include "clock/clock.hpp"
#include "gpio/fake_gpio.hpp"
#include "gpio/gpio_out_trigger.hpp"
#include "i2c/fake_i2c_bus.hpp"
#include "mpu9150/fake_mpu9150.hpp"
#include "mpu9150/mpu9150.hpp"
#include "omega/imu_source.hpp"

namespace omega {
namespace {

constexpr MonoNs kFifoStart = 1'000'000'000;
constexpr MonoNs kSamplePeriod = 1'000'000;   // 1 kHz
constexpr MonoNs kStrobePeriod = 5'000'000;   // a strobe and a read every 5 ms
constexpr std::int64_t kCodeWrapUs = 30'000;  // counts: below 4 g at 8192 per g

/// Accelerometer x counts the microseconds (mod 30 ms): 8192 counts per g.
class MicrosecondCode final : public ImuSignalSource {
 public:
  ImuSample sample(MonoNs t) override {
    ImuSample s;
    const auto code = static_cast<double>((t / 1'000) % kCodeWrapUs);
    s.accel_mps2 = Vec3(code * kStandardGravity / 8192.0, 0.0, kStandardGravity);
    s.temperature_c = 25.0;
    return s;
  }
};

double code_us(const ImuSample& s) {
  return s.accel_mps2.x() * 8192.0 / kStandardGravity;
}

Mpu9150Config fifo_config(std::uint8_t address) {
  Mpu9150Config c;
  c.address = address;
  c.fifo = true;
  c.sample_rate_div = 0;
  c.dlpf_cfg = 1;
  c.accel_range = AccelRange::k4g;
  c.fsync_channel = FsyncChannel::kTempOutL;
  return c;
}

FakeMpu9150Options clock_error(double ppm) {
  FakeMpu9150Options o;
  o.clock_error_ppm = ppm;
  return o;
}

struct FifoRig {
  FifoRig(double ppm_a, double ppm_b, bool long_reads = true,
          std::size_t turn_frames = kFifoTurnFrames)
      : chip_a(clock, &source_a, clock_error(ppm_a)),
        chip_b(clock, &source_b, clock_error(ppm_b)),
        imu_a(bus, clock, fifo_config(0x68)),
        imu_b(bus, clock, fifo_config(0x69)) {
    bus.set_long_reads(long_reads);
    bus.attach(0x68, chip_a);
    bus.attach(0x69, chip_b);
    EXPECT_TRUE(imu_a.bring_up().ok());
    EXPECT_TRUE(imu_b.bring_up().ok());
    auto line = std::make_unique<FakeGpioOutputLine>("FSYNC strobe");
    line->add_listener([this](bool level) { chip_a.set_fsync_level(level); });
    line->add_listener([this](bool level) { chip_b.set_fsync_level(level); });
    line->add_listener([this](bool level) {
      if (level) edges.push_back(clock.now());
    });
    trigger = std::make_unique<GpioOutTrigger>(
        std::move(line), clock,
        GpioOutTriggerConfig{.timing = {.period_ns = kStrobePeriod,
                                        // Late by up to half a period still strobes, as
                                        // in the daemon (sensor_rig.cpp).
                                        .max_lateness_ns = kStrobePeriod / 2,
                                        .dither_ns = kSamplePeriod},
                             .pulse_width_ns = 100'000});
    FifoAcquisitionConfig config;
    config.read_period_ns = kStrobePeriod;
    config.read_on_tick = true;
    config.turn_frames = turn_frames;
    config.alignment.nominal_period_ns = static_cast<double>(kSamplePeriod);
    acquisition = std::make_unique<FifoAcquisition>(*trigger, imu_a, imu_b, clock, config);
  }

  /// Pairs until the clock passes `until`.
  std::vector<SamplePair> run_until(MonoNs until) {
    std::vector<SamplePair> out;
    SamplePair pair;
    while (clock.now() < until) {
      EXPECT_EQ(acquisition->next(pair), AcquireResult::kPair);
      out.push_back(pair);
    }
    return out;
  }

  ManualClock clock{kFifoStart};
  FakeI2cBus bus{clock, FakeBusTiming::fast_mode(), "/dev/i2c-1"};
  MicrosecondCode source_a;
  MicrosecondCode source_b;
  FakeMpu9150 chip_a;
  FakeMpu9150 chip_b;
  Mpu9150 imu_a;
  Mpu9150 imu_b;
  std::unique_ptr<GpioOutTrigger> trigger;
  std::unique_ptr<FifoAcquisition> acquisition;
  std::vector<MonoNs> edges;
};

/// The skew of each settled pair from the time codes (us), away from the
/// code's wrap.
std::vector<double> settled_skews_us(const std::vector<SamplePair>& pairs, MonoNs from) {
  std::vector<double> skews;
  for (const SamplePair& p : pairs) {
    if (p.tick_ns < from || (p.flags & kPairHardwareSync) == 0) continue;
    const double a = code_us(p.imu[0]);
    if (a < 2'000.0 || a > static_cast<double>(kCodeWrapUs) - 2'000.0) continue;
    skews.push_back(code_us(p.imu[1]) - a);
  }
  return skews;
}

double rms(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

TEST(FifoAcquisitionOnFakeChips, ClocksOnePercentOffEitherWayPairWithinTwentyMicroseconds) {
  FifoRig rig(10'000.0, -10'000.0);
  const std::vector<SamplePair> pairs = rig.run_until(kFifoStart + 10'000'000'000);
  // One pair per sample of chip 0 (10 000 ppm fast): none lost, none made up.
  const double span_s = static_cast<double>(pairs.back().tick_ns - pairs.front().tick_ns) * 1e-9;
  EXPECT_NEAR(static_cast<double>(pairs.size() - 1), span_s * 1e3 * 1.01, 1.0);

  std::size_t unsettled_late = 0;
  for (const SamplePair& p : pairs) {
    EXPECT_EQ(p.flags & (kPairAfterMissedTick | kPairSensorFault), 0u) << "seq " << p.seq;
    if (p.tick_ns > kFifoStart + 3'000'000'000 && (p.flags & kPairHardwareSync) == 0) {
      ++unsettled_late;
    }
  }
  EXPECT_EQ(unsettled_late, 0u);
  EXPECT_NE(pairs.front().flags & kPairTimingUnsettled, 0u) << "no clock is fitted at start";

  const std::vector<double> skews = settled_skews_us(pairs, kFifoStart + 4'000'000'000);
  ASSERT_GT(skews.size(), 4'000u);
  EXPECT_LT(rms(skews), 20.0) << "RMS skew in us";
  // A pair's time is chip 0's sample instant, from its fitted clock.
  const AlignmentStatus status = rig.acquisition->alignment();
  EXPECT_NEAR(status.clock_ratio, 1.01 / 0.99, 2e-5);
  EXPECT_TRUE(status.established[0] && status.established[1]);

  const FifoReaderCounters reader = rig.acquisition->reader_counters();
  EXPECT_EQ(reader.overflows[0] + reader.overflows[1], 0u);
  // One wake-up every 5 ms (its strobe, then the drains) for 1 010 pairs.
  EXPECT_LT(static_cast<double>(reader.wakeups) / static_cast<double>(pairs.size()), 0.21);
}

TEST(FifoAcquisitionOnFakeChips, AFiftyMillisecondStallLosesNoSample) {
  FifoRig rig(5'000.0, -5'000.0);
  std::vector<SamplePair> pairs = rig.run_until(kFifoStart + 3'000'000'000);
  rig.clock.advance(50'000'000);  // the reader's host stalls
  std::vector<SamplePair> after = rig.run_until(kFifoStart + 5'000'000'000);
  for (const SamplePair& p : after) {
    EXPECT_EQ(p.flags & (kPairAfterMissedTick | kPairSensorFault | kPairTimingUnsettled), 0u)
        << "seq " << p.seq;
  }
  for (std::size_t i = 1; i < after.size(); ++i) {
    // Chip 0's samples one after another, not one lost.
    const double step = code_us(after[i].imu[0]) - code_us(after[i - 1].imu[0]);
    if (step > 0) {
      EXPECT_NEAR(step, 995.0, 2.0) << "pair " << after[i].seq;
    }
  }
  EXPECT_EQ(rig.acquisition->counters().missed_ticks, 0u);
  EXPECT_LT(rms(settled_skews_us(after, 0)), 20.0);
}

TEST(FifoAcquisitionOnFakeChips, AfterAStallTheChipsAreDrainedInTurnsSoNeitherOverflows) {
  // SMBus blocks, a 58 ms stall: 63 frames wait in each FIFO of 73. Chip
  // 0's whole backlog takes 20 ms to read, by which time chip 1's FIFO
  // would have overflowed; in turns of 16 frames chip 1 is counted 5 ms
  // after chip 0, and both are read down together.
  FifoRig rig(0.0, 0.0, /*long_reads=*/false);
  rig.run_until(kFifoStart + 2'000'000'000);
  rig.clock.advance(58'000'000);
  const std::vector<SamplePair> after = rig.run_until(kFifoStart + 3'000'000'000);
  const FifoReaderCounters reader = rig.acquisition->reader_counters();
  EXPECT_EQ(reader.overflows[0] + reader.overflows[1], 0u);
  EXPECT_EQ(reader.restarts[0] + reader.restarts[1], 0u);
  EXPECT_EQ(rig.acquisition->counters().missed_ticks, 0u);
  for (const SamplePair& p : after) {
    ASSERT_EQ(p.flags & (kPairAfterMissedTick | kPairSensorFault), 0u) << "seq " << p.seq;
  }
}

TEST(FifoAcquisitionOnFakeChips, AStallLongerThanTheFifoIsFlaggedAndRecovered) {
  FifoRig rig(0.0, 3'000.0);
  rig.run_until(kFifoStart + 3'000'000'000);
  rig.clock.advance(120'000'000);  // a full FIFO at 14 bytes a sample holds 73 ms
  const std::vector<SamplePair> after = rig.run_until(kFifoStart + 8'000'000'000);
  const FifoReaderCounters reader = rig.acquisition->reader_counters();
  EXPECT_GE(reader.overflows[0], 1u);
  EXPECT_GE(reader.overflows[1], 1u);
  EXPECT_GE(reader.restarts[0], 1u);
  EXPECT_GT(rig.acquisition->counters().missed_ticks, 50u);
  bool missed_flagged = false;
  bool unsettled = false;
  for (const SamplePair& p : after) {
    missed_flagged |= (p.flags & kPairAfterMissedTick) != 0;
    if (p.tick_ns < kFifoStart + 3'300'000'000) unsettled |= (p.flags & kPairTimingUnsettled) != 0;
  }
  EXPECT_TRUE(missed_flagged);
  EXPECT_TRUE(unsettled) << "a restarted stream's clock is fitted anew";
  // Settled again once the windows refill.
  EXPECT_LT(rms(settled_skews_us(after, kFifoStart + 6'500'000'000)), 20.0);
  EXPECT_EQ(after.back().flags & kPairTimingUnsettled, 0u);
}

/// From each sample's instant to the moment next() handed its pair on, at
/// 1 kHz on a 400 kHz bus read every 5 ms: the latency's 99th percentile.
/// A sample waits up to a read period in its FIFO, then for the turns that
/// read it and its partner.
double latency_p99_ms(bool long_reads, std::size_t turn_frames, double& bus_share) {
  FifoRig rig(5'000.0, -5'000.0, long_reads, turn_frames);
  rig.run_until(kFifoStart + 2'000'000'000);
  const FakeBusCounters bus_before = rig.bus.counters();
  const MonoNs from = rig.clock.now();
  std::vector<double> latency_ms;
  SamplePair pair;
  while (rig.clock.now() < kFifoStart + 6'000'000'000) {
    EXPECT_EQ(rig.acquisition->next(pair), AcquireResult::kPair);
    EXPECT_EQ(pair.flags & (kPairAfterMissedTick | kPairSensorFault), 0u);
    latency_ms.push_back(static_cast<double>(rig.clock.now() - pair.tick_ns) * 1e-6);
  }
  bus_share = static_cast<double>(rig.bus.counters().busy_ns - bus_before.busy_ns) /
              static_cast<double>(rig.clock.now() - from);
  EXPECT_GT(latency_ms.size(), 3'900u);
  EXPECT_EQ(rig.acquisition->reader_counters().overflows[0] +
                rig.acquisition->reader_counters().overflows[1],
            0u);
  std::sort(latency_ms.begin(), latency_ms.end());
  EXPECT_GT(latency_ms.front(), 0.0);
  const double p99 = latency_ms[latency_ms.size() * 99 / 100];
  std::printf("turns of %zu frames, %s reads: latency p50 %.2f p99 %.2f max %.2f ms, bus %.1f %%\n",
              turn_frames, long_reads ? "plain" : "SMBus", latency_ms[latency_ms.size() / 2], p99,
              latency_ms.back(), 100.0 * bus_share);
  return p99;
}

TEST(FifoAcquisitionOnFakeChips, APairWaitsForItsReadAndItsTurnsNotForMore) {
  for (const bool long_reads : {true, false}) {
    double bus = 0.0;
    // One turn a chip (5 frames): a read period, then both chips' drains
    // (82 % of the bus, 4 ms).
    EXPECT_LT(latency_p99_ms(long_reads, kFifoTurnFrames, bus), 10.0);
    EXPECT_LT(bus, 0.85);
    // Turns of one SMBus block (2 frames): a read period and the first
    // turn of both chips (1.7 ms), for more transfers (plain reads: the
    // SMBus reads' cost).
    EXPECT_LT(latency_p99_ms(long_reads, 2, bus), 7.5);
    EXPECT_LT(bus, 0.85);
  }
}

TEST(FifoAcquisitionOnFakeChips, AFrozenOutputIsAFaultNotData) {
  FifoRig rig(0.0, 2'000.0);
  std::vector<SamplePair> pairs = rig.run_until(kFifoStart + 2'000'000'000);
  const MonoNs frozen_at = rig.clock.now();
  rig.chip_b.set_stuck_output(true);
  std::vector<SamplePair> more = rig.run_until(kFifoStart + 2'500'000'000);
  const MonoNs moving_at = rig.clock.now();
  rig.chip_b.set_stuck_output(false);
  pairs.insert(pairs.end(), more.begin(), more.end());
  more = rig.run_until(kFifoStart + 3'000'000'000);
  pairs.insert(pairs.end(), more.begin(), more.end());
  // From the third repeat on (repeats_before_stale) a pair sampled while
  // sensor 2 was frozen is a fault; before and after, none is.
  std::size_t faults = 0;
  for (const SamplePair& p : pairs) {
    const bool fault = (p.flags & kPairSensorFault) != 0;
    if (p.tick_ns > frozen_at + 4'000'000 && p.tick_ns < moving_at) {
      EXPECT_TRUE(fault) << "seq " << p.seq;
      ++faults;
    } else if (p.tick_ns < frozen_at || p.tick_ns > moving_at + 2'000'000) {
      EXPECT_FALSE(fault) << "seq " << p.seq;
    }
  }
  EXPECT_GT(faults, 400u);
  EXPECT_GT(rig.acquisition->counters().stale[1], 400u);
  EXPECT_EQ(rig.acquisition->counters().stale[0], 0u);
}

}  // namespace
}  // namespace omega
