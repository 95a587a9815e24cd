// The whole sampling chain without hardware: the real gpio-out trigger strobes
// two FakeMpu9150s through a FakeGpioOutputLine, the real Mpu9150 drivers read
// them over a 400 kHz FakeI2cBus, and SyncAcquisition pairs the reads, all on
// a ManualClock.
//
// Each chip's accelerometer x count encodes the instant the chip sampled, so
// the tests check against ground truth that a tagged sample was taken after
// its strobe and before its read, not only that the tag bit is set.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "acquisition/sync_acquisition.hpp"
#include "acquisition/sync_timing.hpp"
#include "clock/clock.hpp"
#include "gpio/fake_gpio.hpp"
#include "gpio/gpio_out_trigger.hpp"
#include "i2c/fake_i2c_bus.hpp"
#include "i2c/i2c_timing.hpp"
#include "mpu9150/fake_mpu9150.hpp"
#include "mpu9150/mpu9150.hpp"
#include "omega/imu_source.hpp"

namespace omega {
namespace {

constexpr MonoNs kStart = 1'000'000'000;
constexpr MonoNs kUs = 1'000;
constexpr MonoNs kTickPeriod = 2'500 * kUs;  // 400 Hz pairs
constexpr MonoNs kCodeStepNs = 10 * kUs;     // one accel count per 10 us
constexpr MonoNs kCodeWrap = 30'000;         // counts: wraps every 300 ms, below 4 g

/// The chip sees an accelerometer x reading that counts the time in 10 us
/// steps (at the 4 g range, 8192 counts per g), so the count read tells when
/// the chip took the sample.
class TimeCodeSource final : public ImuSignalSource {
 public:
  ImuSample sample(MonoNs t) override {
    ImuSample s;
    const auto code = static_cast<double>((t / kCodeStepNs) % kCodeWrap);
    s.accel_mps2 = Vec3(code * kStandardGravity / 8192.0, 0.0, kStandardGravity);
    s.temperature_c = 25.0;
    return s;
  }
};

/// How long after the tick the chip took the sample it returned, from the
/// time code (to -10 us: a code covers 10 us).
MonoNs sample_after_tick(std::int16_t code, MonoNs tick_ns) {
  const MonoNs wrap_ns = kCodeWrap * kCodeStepNs;
  MonoNs d = (static_cast<MonoNs>(code) * kCodeStepNs - tick_ns % wrap_ns) % wrap_ns;
  if (d < -wrap_ns / 2) d += wrap_ns;
  if (d > wrap_ns / 2) d -= wrap_ns;
  return d;
}

FakeMpu9150Options chip_options(double ppm) {
  FakeMpu9150Options options;
  options.clock_error_ppm = ppm;
  return options;
}

Mpu9150Config imu_config(std::uint8_t address) {
  Mpu9150Config c;
  c.address = address;
  c.sample_rate_div = 0;  // 1 kHz: the accelerometer's own output rate
  c.dlpf_cfg = 1;
  c.accel_range = AccelRange::k4g;
  c.fsync_channel = FsyncChannel::kTempOutL;
  return c;
}

SyncTimingPlan rig_plan() {
  const FakeBusTiming bus = FakeBusTiming::fast_mode();
  return plan_sync_timing(
      {.tick_period_ns = kTickPeriod,
       .sample_period_ns = 1'000 * kUs,
       .read_ns = bus.bits_ns(i2c_timing::read_block_bits(mpu9150::kSampleBlockBytes)),
       .service_ns = 2 * bus.bits_ns(i2c_timing::read_byte_bits())});
}

struct ChipRig {
  /// strobe_width_ns 0: the plan's width.
  ChipRig(double ppm_a, double ppm_b, MonoNs strobe_width_ns = 0)
      : bus(clock, FakeBusTiming::fast_mode(), "/dev/i2c-1"),
        chip_a(clock, &source_a, chip_options(ppm_a)),
        chip_b(clock, &source_b, chip_options(ppm_b)),
        imu_a(bus, clock, imu_config(0x68)),
        imu_b(bus, clock, imu_config(0x69)),
        plan(rig_plan()) {
    bus.attach(0x68, chip_a);
    bus.attach(0x69, chip_b);
    EXPECT_TRUE(imu_a.bring_up().ok());
    EXPECT_TRUE(imu_b.bring_up().ok());
    EXPECT_TRUE(plan.feasible) << plan.problem;

    auto line = std::make_unique<FakeGpioOutputLine>("FSYNC strobe");
    line->add_listener([this](bool level) { chip_a.set_fsync_level(level); });
    line->add_listener([this](bool level) { chip_b.set_fsync_level(level); });
    trigger = std::make_unique<GpioOutTrigger>(
        std::move(line), clock,
        GpioOutTriggerConfig{
            .timing = {.period_ns = kTickPeriod},
            .pulse_width_ns = strobe_width_ns != 0 ? strobe_width_ns : plan.strobe_width_ns});
    acquisition =
        std::make_unique<SyncAcquisition>(*trigger, imu_a, imu_b, clock,
                                          AcquisitionConfig{.read_delay_ns = plan.read_delay_ns,
                                                            .tick_timeout_ns = 10 * kTickPeriod,
                                                            .tick_period_ns = kTickPeriod,
                                                            .sample_period_ns = 1'000 * kUs});
  }

  std::vector<SamplePair> run(int pairs) {
    std::vector<SamplePair> out;
    out.reserve(static_cast<std::size_t>(pairs));
    for (int i = 0; i < pairs; ++i) {
      SamplePair pair;
      EXPECT_EQ(acquisition->next(pair), AcquireResult::kPair);
      out.push_back(pair);
    }
    return out;
  }

  ManualClock clock{kStart};
  FakeI2cBus bus;
  TimeCodeSource source_a;
  TimeCodeSource source_b;
  FakeMpu9150 chip_a;
  FakeMpu9150 chip_b;
  Mpu9150 imu_a;
  Mpu9150 imu_b;
  SyncTimingPlan plan;
  std::unique_ptr<GpioOutTrigger> trigger;
  std::unique_ptr<SyncAcquisition> acquisition;
};

/// Both samples of a pair were taken after its strobe and before their reads ended.
void expect_samples_follow_the_strobe(const SamplePair& p) {
  for (std::size_t c = 0; c < 2; ++c) {
    const MonoNs after = sample_after_tick(p.raw[c].accel[0], p.tick_ns);
    EXPECT_GT(after, -kCodeStepNs) << "seq " << p.seq << " chip " << c;
    EXPECT_LE(after, p.read_done_ns[c] - p.tick_ns) << "seq " << p.seq << " chip " << c;
  }
}

TEST(AcquisitionOnFakeChips, EveryPairIsSyncedAndTaggedAndFollowsItsStrobe) {
  ChipRig rig(0.0, 20.0);
  const std::vector<SamplePair> pairs = rig.run(2000);
  for (const SamplePair& p : pairs) {
    ASSERT_EQ(p.flags, kPairHardwareSync) << "seq " << p.seq;
    ASSERT_EQ(p.fsync_tag[0], 1);
    ASSERT_EQ(p.fsync_tag[1], 1);
    expect_samples_follow_the_strobe(p);
    EXPECT_NEAR(p.imu[0].accel_mps2.z(), kStandardGravity, 0.01);
  }
  const AcquisitionCounters c = rig.acquisition->counters();
  EXPECT_EQ(c.ticks, 2000u);
  EXPECT_EQ(c.pairs, 2000u);
  EXPECT_EQ(c.misaligned_pairs, 0u);
  EXPECT_EQ(c.missed_ticks, 0u);
  EXPECT_EQ(c.overruns, 0u);
  EXPECT_EQ(c.sensor_faults, 0u);
  // Back to back: the second read ends one 14-byte block read (157 bits at 400 kHz) later.
  EXPECT_EQ(c.skew.min_ns, 392'500);
  EXPECT_EQ(c.skew.max_ns, 392'500);
  EXPECT_EQ(c.skew.median_ns, 392'500);
  for (const Mpu9150* imu : {&rig.imu_a, &rig.imu_b}) {
    EXPECT_EQ(imu->counters().reads, 2000u);
    EXPECT_EQ(imu->counters().bad_transfers, 0u);
    EXPECT_EQ(imu->counters().data_ready_misses, 0u);  // a fresh sample every pair
  }
}

TEST(AcquisitionOnFakeChips, AStrobeMissedByOneChipFlagsExactlyThosePairs) {
  ChipRig rig(0.0, 20.0);
  std::vector<SamplePair> pairs = rig.run(100);
  rig.chip_b.miss_strobes(3);  // strobes of pairs 100, 101, 102
  const std::vector<SamplePair> more = rig.run(50);
  pairs.insert(pairs.end(), more.begin(), more.end());
  rig.chip_a.miss_strobes(1);  // pair 150
  const std::vector<SamplePair> last = rig.run(50);
  pairs.insert(pairs.end(), last.begin(), last.end());

  std::vector<std::uint64_t> flagged;
  for (const SamplePair& p : pairs) {
    if ((p.flags & kPairTagMismatch) != 0) flagged.push_back(p.seq);
    EXPECT_EQ(p.flags & ~kPairTagMismatch, kPairHardwareSync) << "seq " << p.seq;
    expect_samples_follow_the_strobe(p);  // the data is good; only the proof is missing
  }
  EXPECT_EQ(flagged, (std::vector<std::uint64_t>{100, 101, 102, 150}));
  EXPECT_EQ(pairs[101].fsync_tag[0], 1);
  EXPECT_EQ(pairs[101].fsync_tag[1], 0);
  EXPECT_EQ(pairs[150].fsync_tag[0], 0);
  EXPECT_EQ(pairs[150].fsync_tag[1], 1);
  EXPECT_EQ(rig.acquisition->counters().misaligned_pairs, 4u);
}

TEST(AcquisitionOnFakeChips, ClockErrorsBetweenTheChipsDoNotBreakTagging) {
  // 1 % fast against 1 % slow, the datasheet's bound for the gyro PLL: over
  // 10 s the chips' phases against the strobe sweep fifty full periods.
  ChipRig rig(10'000.0, -10'000.0);
  const std::uint64_t samples_a = rig.chip_a.samples_taken();
  const std::uint64_t samples_b = rig.chip_b.samples_taken();
  const std::vector<SamplePair> pairs = rig.run(4000);
  for (const SamplePair& p : pairs) {
    ASSERT_EQ(p.flags, kPairHardwareSync) << "seq " << p.seq;
    expect_samples_follow_the_strobe(p);
  }
  EXPECT_EQ(rig.acquisition->counters().misaligned_pairs, 0u);
  // The drift is real: 2 % of 10 s of 1 kHz samples.
  const auto taken_a = static_cast<double>(rig.chip_a.samples_taken() - samples_a);
  const auto taken_b = static_cast<double>(rig.chip_b.samples_taken() - samples_b);
  EXPECT_NEAR(taken_a - taken_b, 200.0, 5.0);
  for (const Mpu9150* imu : {&rig.imu_a, &rig.imu_b}) {
    EXPECT_EQ(imu->counters().data_ready_misses, 0u);
  }
}

TEST(AcquisitionOnFakeChips, AFewMicrosecondStrobeLeavesEarlyPhasesUntagged) {
  // Small clock errors sweep each chip's phase against the strobe over whole
  // periods (200 ppm: one period in 2000 pairs; 400 ppm: two). With a 5 us
  // strobe a read finds the sample after the tagged one whenever the chip
  // sampled 5 us .. (snapshot - 1 ms) after the edge. The snapshot is taken
  // when the register pointer is set, 29 bits (72.5 us) into the transfer:
  // at +1.1125 ms for the first chip (10.75 % of phases) and +1.505 ms for
  // the second (50 %).
  ChipRig rig(200.0, -400.0, 5 * kUs);
  const std::vector<SamplePair> pairs = rig.run(2000);
  int untagged_a = 0;
  int untagged_b = 0;
  std::uint64_t both_tagged = 0;
  for (const SamplePair& p : pairs) {
    untagged_a += p.fsync_tag[0] == 0 ? 1 : 0;
    untagged_b += p.fsync_tag[1] == 0 ? 1 : 0;
    both_tagged += (p.fsync_tag[0] == 1 && p.fsync_tag[1] == 1) ? 1 : 0;
    expect_samples_follow_the_strobe(p);  // the timing holds; the tag cannot show it
  }
  EXPECT_NEAR(untagged_a / 2000.0, 0.1075, 0.02);
  EXPECT_NEAR(untagged_b / 2000.0, 0.50, 0.02);
  EXPECT_EQ(rig.acquisition->counters().misaligned_pairs, 2000u - both_tagged);
}

}  // namespace
}  // namespace omega
