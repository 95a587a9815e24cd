// Synchronous acquisition on a ManualClock with sensor doubles: every flag and
// counter checked exactly, the skew statistics, the timing plan, and a model of
// the FSYNC latch that shows why the strobe must cover the read window.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <functional>
#include <thread>
#include <vector>

#include "acquisition/duration_histogram.hpp"
#include "acquisition/sync_acquisition.hpp"
#include "acquisition/sync_timing.hpp"
#include "allocation_counter.hpp"
#include "clock/clock.hpp"
#include "gpio/fake_gpio.hpp"
#include "gpio/fake_trigger.hpp"
#include "gpio/gpio_out_trigger.hpp"

namespace omega {
namespace {

constexpr MonoNs kStart = 1'000'000'000;
constexpr MonoNs kMs = 1'000'000;
constexpr MonoNs kUs = 1'000;

/// A sensor whose reads take a set time on the ManualClock and return what
/// the script says, in order; after the script, `fallback`.
class ScriptedSensor final : public Sensor {
 public:
  struct Step {
    SensorReadStatus status = SensorReadStatus::kOk;
    std::uint8_t tag = 1;
    MonoNs extra_ns = 0;  ///< added to this read's duration
  };

  ScriptedSensor(ManualClock& clock, MonoNs read_ns, std::int16_t id)
      : clock_(clock), read_ns_(read_ns), id_(id) {}

  std::deque<Step> script;
  Step fallback;

  SensorReadStatus read(SensorRead& out) noexcept override {
    Step step = fallback;
    if (!script.empty()) {
      step = script.front();
      script.pop_front();
    }
    read_starts.push_back(clock_.now());
    clock_.advance(read_ns_ + step.extra_ns);
    out.done_ns = clock_.now();
    out.fsync_tag = step.tag;
    out.raw.accel = {id_, static_cast<std::int16_t>(reads_), 0};
    out.si.accel_mps2 = Vec3(id_, static_cast<double>(reads_), 0.0);
    ++reads_;
    return step.status;
  }
  void service() noexcept override { ++services; }
  [[nodiscard]] bool healthy() const noexcept override { return true; }

  std::vector<MonoNs> read_starts;
  int services = 0;

 private:
  ManualClock& clock_;
  MonoNs read_ns_;
  std::int16_t id_;
  int reads_ = 0;
};

AcquisitionConfig default_config() {
  return {.read_delay_ns = 1100 * kUs,
          .tick_timeout_ns = 100 * kMs,
          .tick_period_ns = 2500 * kUs,
          .sample_period_ns = kMs};
}

struct Rig {
  explicit Rig(FakeTriggerConfig trigger_config = {.period_ns = 2500 * kUs},
               AcquisitionConfig config = default_config(), MonoNs read_ns = 500 * kUs)
      : clock(kStart),
        trigger(clock, trigger_config),
        first(clock, read_ns, 1),
        second(clock, read_ns, 2),
        acquisition(trigger, first, second, clock, config) {}
  ManualClock clock;
  FakeTrigger trigger;
  ScriptedSensor first;
  ScriptedSensor second;
  SyncAcquisition acquisition;

  std::vector<SamplePair> run(int pairs) {
    std::vector<SamplePair> out;
    for (int i = 0; i < pairs; ++i) {
      SamplePair pair;
      EXPECT_EQ(acquisition.next(pair), AcquireResult::kPair);
      out.push_back(pair);
    }
    return out;
  }
};

// --- pairs, flags and counters ------------------------------------------

TEST(SyncAcquisition, CleanPairsCarryTickTimesReadTimesTagsAndOnlyTheSyncFlag) {
  Rig rig;
  const std::vector<SamplePair> pairs = rig.run(10);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const SamplePair& p = pairs[k];
    const MonoNs tick = rig.trigger.due(k);
    EXPECT_EQ(p.seq, k);
    EXPECT_EQ(p.tick_ns, tick);
    EXPECT_EQ(rig.first.read_starts[k], tick + 1100 * kUs);  // first read after the read delay
    EXPECT_EQ(p.read_done_ns[0], tick + 1600 * kUs);
    EXPECT_EQ(p.read_done_ns[1], tick + 2100 * kUs);  // second read back to back
    EXPECT_EQ(p.fsync_tag[0], 1);
    EXPECT_EQ(p.fsync_tag[1], 1);
    EXPECT_EQ(p.flags, kPairHardwareSync);
    EXPECT_EQ(p.raw[0].accel[0], 1);
    EXPECT_EQ(p.raw[1].accel[0], 2);
    EXPECT_EQ(p.raw[1].accel[1], static_cast<std::int16_t>(k));
    EXPECT_DOUBLE_EQ(p.imu[1].accel_mps2.y(), static_cast<double>(k));
  }
  const AcquisitionCounters c = rig.acquisition.counters();
  EXPECT_EQ(c.ticks, 10u);
  EXPECT_EQ(c.pairs, 10u);
  EXPECT_EQ(c.misaligned_pairs, 0u);
  EXPECT_EQ(c.missed_ticks, 0u);
  EXPECT_EQ(c.overruns, 0u);
  EXPECT_EQ(c.sensor_faults, 0u);
  EXPECT_EQ(c.recoveries, 0u);
  EXPECT_EQ(c.timeouts, 0u);
  EXPECT_EQ(c.skew.count, 10u);
  EXPECT_EQ(c.skew.min_ns, 500 * kUs);
  EXPECT_EQ(c.skew.median_ns, 500 * kUs);
  EXPECT_EQ(c.skew.max_ns, 500 * kUs);
  EXPECT_EQ(rig.first.services, 10);
  EXPECT_EQ(rig.second.services, 10);
}

TEST(SyncAcquisition, TagsThatDisagreeOrAreMissingFlagExactlyThosePairs) {
  Rig rig;
  for (int k = 0; k < 8; ++k) {
    rig.first.script.push_back({.tag = static_cast<std::uint8_t>(k == 5 ? 0 : 1)});
    rig.second.script.push_back({.tag = static_cast<std::uint8_t>(k == 2 || k == 5 ? 0 : 1)});
  }
  const std::vector<SamplePair> pairs = rig.run(8);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const bool bad = k == 2 || k == 5;  // 2: tags disagree; 5: both missing on a strobed rig
    EXPECT_EQ(pairs[k].flags, kPairHardwareSync | (bad ? kPairTagMismatch : 0u)) << k;
  }
  EXPECT_EQ(pairs[2].fsync_tag[1], 0);
  EXPECT_EQ(rig.acquisition.counters().misaligned_pairs, 2u);
}

TEST(SyncAcquisition, WithoutHardwareSyncOnlyDisagreeingTagsAreAMismatch) {
  Rig rig({.period_ns = 2500 * kUs, .hardware_synchronous = false, .mode = TriggerMode::kTimer});
  rig.first.fallback.tag = 0;
  rig.second.fallback.tag = 0;
  rig.second.script = {{.tag = 0}, {.tag = 1}};  // pair 1: 0 against 1
  const std::vector<SamplePair> pairs = rig.run(4);
  EXPECT_EQ(pairs[0].flags, 0u);
  EXPECT_EQ(pairs[1].flags, kPairTagMismatch);
  EXPECT_EQ(pairs[2].flags, 0u);
  EXPECT_EQ(rig.acquisition.counters().misaligned_pairs, 1u);
}

TEST(SyncAcquisition, APairAfterLostTicksIsFlaggedAndTheLossCounted) {
  Rig rig;
  rig.trigger.drop_ticks(3, 2);
  const std::vector<SamplePair> pairs = rig.run(6);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    EXPECT_EQ(pairs[k].flags, kPairHardwareSync | (k == 3 ? kPairAfterMissedTick : 0u)) << k;
    EXPECT_EQ(pairs[k].seq, k);  // pairs stay contiguous; the loss is in the flags
  }
  EXPECT_EQ(pairs[3].tick_ns, rig.trigger.due(5));
  const AcquisitionCounters c = rig.acquisition.counters();
  EXPECT_EQ(c.missed_ticks, 2u);
  EXPECT_EQ(c.ticks, 6u);
  // Three periods for one tick plus the two lost: the spacing promised.
  EXPECT_EQ(c.irregular_ticks, 0u);
  EXPECT_EQ(c.tick_interval_error.count, 5u);
  EXPECT_EQ(c.tick_interval_error.max_ns, 0);
}

TEST(SyncAcquisition, ATickOffItsSpacingByMoreThanAQuarterPeriodIsFlaggedIrregular) {
  // Each tick up to 500 us either side of its time; short reads, so none is
  // missed: spacings from 1.5 to 3.5 ms against the 2.5 ms promised.
  Rig rig({.period_ns = 2500 * kUs, .jitter_ns = 500 * kUs, .seed = 7}, default_config(),
          100 * kUs);
  const std::vector<SamplePair> pairs = rig.run(400);
  std::uint64_t irregular = 0;
  MonoNs largest = 0;
  EXPECT_EQ(pairs[0].flags & kPairIrregularTick, 0u) << "the first tick has nothing to be off";
  for (std::size_t k = 1; k < pairs.size(); ++k) {
    ASSERT_EQ(pairs[k].tick_ns, rig.trigger.due(k));
    ASSERT_EQ(pairs[k].flags & kPairAfterMissedTick, 0u);
    const MonoNs error = std::abs(rig.trigger.due(k) - rig.trigger.due(k - 1) - 2500 * kUs);
    largest = std::max(largest, error);
    const bool off = error > 625 * kUs;
    EXPECT_EQ((pairs[k].flags & kPairIrregularTick) != 0, off) << k << ": " << error << " ns off";
    if (off) ++irregular;
  }
  // Two independent offsets: about (1 - 625/1000)^2 = 14 % of the spacings.
  EXPECT_GT(irregular, 30u);
  EXPECT_LT(irregular, 90u);
  const AcquisitionCounters c = rig.acquisition.counters();
  EXPECT_EQ(c.irregular_ticks, irregular);
  EXPECT_EQ(c.tick_interval_error.count, 399u);
  EXPECT_EQ(c.tick_interval_error.max_ns, largest);
  EXPECT_GT(largest, 800 * kUs);
}

TEST(SyncAcquisition, ReadsPastTheNextTickAreAnOverrunAndTheTickAfterIsMissed) {
  Rig rig;
  // Pair 2's second read takes 1.5 ms extra: reads end at tick + 3.6 ms > tick + 2.5 ms.
  rig.second.script = {{}, {}, {.extra_ns = 1500 * kUs}};
  const std::vector<SamplePair> pairs = rig.run(5);
  EXPECT_EQ(pairs[1].flags, kPairHardwareSync);
  EXPECT_EQ(pairs[2].flags, kPairHardwareSync | kPairOverrun);
  EXPECT_EQ(pairs[2].read_done_ns[1] - pairs[2].tick_ns, 3600 * kUs);
  EXPECT_EQ(pairs[3].flags, kPairHardwareSync | kPairAfterMissedTick);
  EXPECT_EQ(pairs[3].tick_ns, rig.trigger.due(4));
  EXPECT_EQ(pairs[4].flags, kPairHardwareSync);
  const AcquisitionCounters c = rig.acquisition.counters();
  EXPECT_EQ(c.overruns, 1u);
  EXPECT_EQ(c.missed_ticks, 1u);
}

TEST(SyncAcquisition, APairReadPastTheTagWindowIsCountedLateWhateverItsTags) {
  // Window 2.2 ms after the tick; clean reads end at 2.1 ms.
  AcquisitionConfig config = default_config();
  config.tag_window_ns = 2200 * kUs;
  Rig rig({.period_ns = 2500 * kUs}, config);
  // Pair 1: the second read ends at 2.2 ms, on the boundary (not late).
  // Pair 2: it ends 0.3 ms past the window with both tags intact (late, aligned).
  // Pair 3: the first read runs long and the second loses its tag (late, misaligned).
  rig.second.script = {{}, {.extra_ns = 100 * kUs}, {.extra_ns = 300 * kUs}, {.tag = 0}};
  rig.first.script = {{}, {}, {}, {.extra_ns = 200 * kUs}};
  const std::vector<SamplePair> pairs = rig.run(5);
  EXPECT_EQ(pairs[3].flags, kPairHardwareSync | kPairTagMismatch);
  const AcquisitionCounters c = rig.acquisition.counters();
  EXPECT_EQ(c.late_pairs, 2u);
  EXPECT_EQ(c.misaligned_pairs, 1u);
  EXPECT_EQ(c.overruns, 0u);
}

TEST(SyncAcquisition, WithoutATagWindowOrHardwareSyncNothingIsLate) {
  Rig unjudged;  // default_config() sets no window
  unjudged.second.fallback.extra_ns = 300 * kUs;
  unjudged.run(3);
  EXPECT_EQ(unjudged.acquisition.counters().late_pairs, 0u);

  AcquisitionConfig config = default_config();
  config.tag_window_ns = 2200 * kUs;
  Rig timer({.period_ns = 2500 * kUs, .hardware_synchronous = false}, config);
  timer.second.fallback.extra_ns = 300 * kUs;
  timer.run(3);
  EXPECT_EQ(timer.acquisition.counters().late_pairs, 0u);
}

TEST(SyncAcquisition, ReadsEndingExactlyOnTheNextTickAreNotAnOverrun) {
  // 1.1 ms delay + 0.5 ms + 0.9 ms = 2.5 ms: the boundary itself is on time.
  Rig rig;
  rig.second.fallback.extra_ns = 400 * kUs;
  const std::vector<SamplePair> pairs = rig.run(3);
  EXPECT_EQ(pairs[0].flags, kPairHardwareSync);
  EXPECT_EQ(rig.acquisition.counters().overruns, 0u);
}

TEST(SyncAcquisition, FailedAndNotReadyReadsAreFaultsAndRecoveryIsFlagged) {
  Rig rig;
  using S = SensorReadStatus;
  rig.first.script = {{}, {.status = S::kFailed, .tag = 1}, {}, {}, {}, {}};
  rig.second.script = {{},
                       {},
                       {.status = S::kNotReady, .tag = 0},
                       {.status = S::kNotReady},
                       {.status = S::kRecovered},
                       {}};
  const std::vector<SamplePair> pairs = rig.run(6);
  EXPECT_EQ(pairs[0].flags, kPairHardwareSync);
  EXPECT_EQ(pairs[1].flags, kPairHardwareSync | kPairSensorFault);  // no mismatch judged
  EXPECT_EQ(pairs[1].fsync_tag[0], 0);
  EXPECT_EQ(pairs[1].raw[0].accel[0], 0);  // the failed sensor's values are zeroed
  EXPECT_EQ(pairs[1].raw[1].accel[0], 2);  // the other one is kept
  EXPECT_EQ(pairs[2].flags, kPairHardwareSync | kPairSensorFault);
  EXPECT_EQ(pairs[3].flags, kPairHardwareSync | kPairSensorFault);
  EXPECT_EQ(pairs[4].flags, kPairHardwareSync | kPairSensorRecovered);
  EXPECT_EQ(pairs[4].raw[1].accel[0], 2);  // a recovered read is a good read
  EXPECT_EQ(pairs[5].flags, kPairHardwareSync);
  const AcquisitionCounters c = rig.acquisition.counters();
  EXPECT_EQ(c.sensor_faults, 3u);
  EXPECT_EQ(c.read_failures, (std::array<std::uint64_t, 2>{1, 0}));
  EXPECT_EQ(c.not_ready, (std::array<std::uint64_t, 2>{0, 2}));
  EXPECT_EQ(c.recoveries, 1u);
  EXPECT_EQ(c.misaligned_pairs, 0u);
  EXPECT_EQ(c.skew.count, 3u);       // only pairs with both reads good
  EXPECT_EQ(rig.first.services, 6);  // service() runs every cycle, faults or not
  EXPECT_EQ(rig.second.services, 6);
}

TEST(SyncAcquisition, SkewStatisticsFollowTheDistributionNotItsMean) {
  Rig rig;
  // Second read: 90 pairs at 300 us, 10 at 1200 us. Median 300 us, p99 1200 us,
  // while the mean (390 us) would be wrong for both.
  for (int k = 0; k < 100; ++k) {
    rig.second.script.push_back({.extra_ns = (k % 10 == 3 ? 1200 : 300) * kUs - 500 * kUs});
  }
  rig.run(100);
  const DurationStats s = rig.acquisition.counters().skew;
  EXPECT_EQ(s.count, 100u);
  EXPECT_EQ(s.min_ns, 300 * kUs);
  EXPECT_EQ(s.max_ns, 1200 * kUs);
  // Within one histogram bin (1/16 of the value's power of two).
  EXPECT_NEAR(static_cast<double>(s.median_ns), 300e3, 300e3 / 16);
  EXPECT_NEAR(static_cast<double>(s.p99_ns), 1200e3, 1200e3 / 16);
}

TEST(SyncAcquisition, TimeoutsStopsAndTriggerErrorsAreReportedNotPaired) {
  Rig rig({.period_ns = 2500 * kUs}, {.read_delay_ns = 1100 * kUs,
                                      .tick_timeout_ns = 5 * kMs,
                                      .tick_period_ns = 2500 * kUs,
                                      .sample_period_ns = kMs});
  rig.trigger.stall(kStart + 3 * kMs, 20 * kMs);
  SamplePair pair;
  EXPECT_EQ(rig.acquisition.next(pair), AcquireResult::kPair);
  EXPECT_EQ(rig.acquisition.next(pair), AcquireResult::kTimeout);
  EXPECT_EQ(rig.first.read_starts.size(), 1u);  // nothing was read for the timeout
  rig.trigger.stop();
  EXPECT_EQ(rig.acquisition.next(pair), AcquireResult::kStopped);
  const AcquisitionCounters c = rig.acquisition.counters();
  EXPECT_EQ(c.timeouts, 1u);
  EXPECT_EQ(c.pairs, 1u);

  ManualClock clock(kStart);
  auto line = std::make_unique<FakeGpioOutputLine>();
  FakeGpioOutputLine* raw_line = line.get();
  GpioOutTrigger strobe(std::move(line), clock,
                        {.timing = {.period_ns = 2500 * kUs}, .pulse_width_ns = 1100 * kUs});
  ScriptedSensor a(clock, 500 * kUs, 1);
  ScriptedSensor b(clock, 500 * kUs, 2);
  SyncAcquisition acquisition(strobe, a, b, clock, default_config());
  raw_line->fail_next_sets(1);
  EXPECT_EQ(acquisition.next(pair), AcquireResult::kTriggerError);
  EXPECT_EQ(acquisition.next(pair), AcquireResult::kPair);
  EXPECT_EQ(pair.flags, kPairHardwareSync | kPairAfterMissedTick);
  EXPECT_EQ(acquisition.counters().trigger_errors, 1u);
  EXPECT_EQ(acquisition.counters().missed_ticks, 1u);
}

TEST(SyncAcquisition, RejectsConfigurationsThatCannotWork) {
  ManualClock clock(kStart);
  FakeTrigger strobed(clock, {.period_ns = 2500 * kUs});
  FakeTrigger timer(
      clock, {.period_ns = 2500 * kUs, .hardware_synchronous = false, .mode = TriggerMode::kTimer});
  ScriptedSensor a(clock, 500 * kUs, 1);
  ScriptedSensor b(clock, 500 * kUs, 2);
  auto message = [&](Trigger& t, Sensor& s1, Sensor& s2, AcquisitionConfig c) -> std::string {
    try {
      SyncAcquisition acq(t, s1, s2, clock, c);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  AcquisitionConfig early = default_config();
  early.read_delay_ns = 800 * kUs;
  const std::string m = message(strobed, a, b, early);
  EXPECT_NE(m.find("shorter than one internal sample period 1000 us"), std::string::npos) << m;
  EXPECT_NE(m.find("plan_sync_timing"), std::string::npos) << m;
  EXPECT_EQ(message(timer, a, b, early), "");  // no tag to prove on a timer

  AcquisitionConfig late = default_config();
  late.read_delay_ns = 2500 * kUs;
  EXPECT_NE(message(strobed, a, b, late).find("rate_hz"), std::string::npos);
  AcquisitionConfig no_timeout = default_config();
  no_timeout.tick_timeout_ns = 0;
  EXPECT_NE(message(strobed, a, b, no_timeout), "");
  AcquisitionConfig no_period = default_config();
  no_period.tick_period_ns = 0;
  EXPECT_NE(message(strobed, a, b, no_period), "");
  EXPECT_NE(message(strobed, a, a, default_config()).find("two different sensors"),
            std::string::npos);
}

TEST(SyncAcquisition, NextAllocatesNothing) {
  ManualClock clock(kStart);
  auto owned = std::make_unique<FakeGpioOutputLine>();
  int edges = 0;
  owned->add_listener([&edges](bool) { ++edges; });
  GpioOutTrigger strobe(std::move(owned), clock,
                        {.timing = {.period_ns = 2500 * kUs}, .pulse_width_ns = 1100 * kUs});
  ScriptedSensor a(clock, 500 * kUs, 1);
  ScriptedSensor b(clock, 500 * kUs, 2);
  a.read_starts.reserve(2000);
  b.read_starts.reserve(2000);
  SyncAcquisition acquisition(strobe, a, b, clock, default_config());
  SamplePair pair;
  ASSERT_EQ(acquisition.next(pair), AcquireResult::kPair);  // warm-up
  const std::uint64_t before = test::allocation_count();
  for (int i = 0; i < 1000; ++i) acquisition.next(pair);
  const AcquisitionCounters c = acquisition.counters();
  EXPECT_EQ(test::allocation_count() - before, 0u);
  EXPECT_EQ(c.pairs, 1001u);
  EXPECT_EQ(edges, 2 * 1001);
}

TEST(SyncAcquisition, CountersCanBeReadFromAnotherThreadWhileSampling) {
  Rig rig;
  rig.first.read_starts.reserve(20000);
  rig.second.read_starts.reserve(20000);
  std::atomic<bool> done{false};
  std::atomic<bool> inconsistent{false};
  std::atomic<int> snapshots{0};
  // Each counter is its own relaxed atomic: a snapshot is not one instant
  // across counters, but every counter only ever grows.
  std::thread reader([&] {
    AcquisitionCounters last;
    while (!done.load()) {
      const AcquisitionCounters c = rig.acquisition.counters();
      if (c.pairs < last.pairs || c.ticks < last.ticks || c.skew.count < last.skew.count) {
        inconsistent = true;
      }
      last = c;
      snapshots.fetch_add(1);
    }
  });
  // Every 1000 pairs, wait for the reader to take a snapshot, so reads and
  // writes really interleave however the threads are scheduled.
  auto wait_for_snapshot = [&] {
    const int seen = snapshots.load();
    while (snapshots.load() == seen) std::this_thread::yield();
  };
  SamplePair pair;
  for (int i = 0; i < 20000; ++i) {
    if (i % 1000 == 0) wait_for_snapshot();
    rig.acquisition.next(pair);
  }
  wait_for_snapshot();
  done = true;
  reader.join();
  EXPECT_FALSE(inconsistent.load());
  EXPECT_GE(snapshots.load(), 21);
  EXPECT_EQ(rig.acquisition.counters().pairs, 20000u);
}

// --- histogram ----------------------------------------------------------

TEST(DurationHistogram, BinsCoverEveryValueContiguouslyWithBoundedWidth) {
  std::uint64_t expected_low = 0;
  for (std::size_t b = 0; b + 1 < DurationHistogram::kBins; ++b) {
    ASSERT_EQ(DurationHistogram::bin_low(b), expected_low) << b;
    const std::uint64_t high = DurationHistogram::bin_high(b);
    if (b >= DurationHistogram::kSubBins) {
      EXPECT_LE((high - expected_low) * 16, expected_low) << b;  // width <= low / 16
    }
    EXPECT_EQ(DurationHistogram::bin_of(expected_low), b);
    EXPECT_EQ(DurationHistogram::bin_of(high - 1), b);
    expected_low = high;
  }
  EXPECT_EQ(DurationHistogram::bin_of(std::uint64_t{1} << 50), DurationHistogram::kBins - 1);
}

TEST(DurationHistogram, PercentilesOfAKnownSample) {
  DurationHistogram h;
  EXPECT_EQ(h.stats().count, 0u);
  // 1..1000 us: median 500 us, p99 990 us.
  for (int v = 1; v <= 1000; ++v) h.record(v * kUs);
  h.record(-5);  // counts as 0
  const DurationStats s = h.stats();
  EXPECT_EQ(s.count, 1001u);
  EXPECT_EQ(s.min_ns, 0);
  EXPECT_EQ(s.max_ns, 1000 * kUs);
  EXPECT_NEAR(static_cast<double>(s.median_ns), 500e3, 500e3 / 16);
  EXPECT_NEAR(static_cast<double>(s.p99_ns), 990e3, 990e3 / 16);
}

// --- timing plan --------------------------------------------------------

TEST(SyncTimingPlan, OneKilohertzPairsFromOneKilohertzChipsDoNotFitAt400kHz) {
  const SyncTimingPlan plan = plan_sync_timing({.tick_period_ns = kMs,
                                                .sample_period_ns = kMs,
                                                .read_ns = 500 * kUs,
                                                .service_ns = 100 * kUs});
  EXPECT_FALSE(plan.feasible);
  EXPECT_EQ(plan.read_delay_ns, 1020 * kUs + 20 * kUs);  // 1 ms + 2 % + guard
  EXPECT_EQ(plan.strobe_width_ns, plan.read_delay_ns);
  // A read must start while the strobe's last tagged sample is the newest:
  // before the strobe falls plus one sample at the fast tolerance (0.98 ms).
  EXPECT_EQ(plan.tag_window_ns, 1040 * kUs + 980 * kUs);
  EXPECT_EQ(plan.cycle_ns, 1040 * kUs + 100 * kUs + 1000 * kUs + 100 * kUs);
  EXPECT_NEAR(plan.max_pair_rate_hz, 446.4, 0.1);
  EXPECT_NE(plan.problem.find("a 1000 Hz pair rate leaves 1.000 ms per pair"), std::string::npos)
      << plan.problem;
  EXPECT_NE(plan.problem.find("at most 446 Hz"), std::string::npos) << plan.problem;
}

TEST(SyncTimingPlan, FourHundredHertzFits) {
  const SyncTimingPlan plan = plan_sync_timing({.tick_period_ns = 2500 * kUs,
                                                .sample_period_ns = kMs,
                                                .read_ns = 500 * kUs,
                                                .service_ns = 100 * kUs});
  EXPECT_TRUE(plan.feasible) << plan.problem;
  EXPECT_TRUE(plan.problem.empty());
}

TEST(FreeRunningTimingPlan, ReadsStartAtTheTickSoThePairIsOnlyTheReads) {
  // 400 kHz: 0.453 ms per 14-byte read, SCHED_FIFO wake-up 0.1 ms.
  const SyncTimingInput at_400khz{.tick_period_ns = 2 * kMs,
                                  .sample_period_ns = kMs,
                                  .read_ns = 453 * kUs,
                                  .service_ns = 160 * kUs,
                                  .wake_latency_ns = 100 * kUs};
  const SyncTimingPlan plan = plan_free_running_timing(at_400khz);
  EXPECT_TRUE(plan.feasible) << plan.problem;
  EXPECT_EQ(plan.read_delay_ns, 0);
  EXPECT_EQ(plan.strobe_width_ns, 0);
  EXPECT_EQ(plan.cycle_ns, (100 + 2 * 453 + 160) * kUs);
  EXPECT_NEAR(plan.max_pair_rate_hz, 857.6, 0.1);
  // With a strobe to prove, the same bus allows far less.
  EXPECT_LT(plan_sync_timing(at_400khz).max_pair_rate_hz, 0.55 * plan.max_pair_rate_hz);

  SyncTimingInput at_1khz = at_400khz;
  at_1khz.tick_period_ns = kMs;
  const SyncTimingPlan too_fast = plan_free_running_timing(at_1khz);
  EXPECT_FALSE(too_fast.feasible);
  EXPECT_NE(too_fast.problem.find("a 1000 Hz pair rate leaves 1.000 ms per pair, but a pair "
                                  "needs 1.166 ms"),
            std::string::npos)
      << too_fast.problem;
  EXPECT_NE(too_fast.problem.find("at most 857 Hz"), std::string::npos) << too_fast.problem;
}

TEST(SyncTimingPlan, AReadLongerThanASamplePeriodCannotBeTagged) {
  // 100 kHz: a 14-byte read takes about 2 ms, longer than the 1 ms sample.
  const SyncTimingPlan plan =
      plan_sync_timing({.tick_period_ns = 20 * kMs, .sample_period_ns = kMs, .read_ns = 2 * kMs});
  EXPECT_FALSE(plan.feasible);
  EXPECT_EQ(plan.max_pair_rate_hz, 0.0);
  EXPECT_NE(plan.problem.find("400 kHz"), std::string::npos) << plan.problem;
  // The same read against 4 ms samples (SMPLRT_DIV = 3) fits.
  EXPECT_TRUE(plan_sync_timing(
                  {.tick_period_ns = 20 * kMs, .sample_period_ns = 4 * kMs, .read_ns = 2 * kMs})
                  .feasible);
}

TEST(SyncTimingPlan, NonsenseInputIsAProblemNotACrash) {
  EXPECT_FALSE(plan_sync_timing({}).feasible);
  EXPECT_FALSE(plan_sync_timing({}).problem.empty());
}

// --- why the strobe must cover the read window ---------------------------

/// A chip model reduced to its FSYNC latch and its free-running sample clock:
/// the tag of a sample is 1 when the pin was high at any time since the
/// previous sample (the latch catches the edge and is re-armed from the pin
/// level after each sample); a read returns the latest sample before it starts.
class LatchModelChip final : public Sensor {
 public:
  LatchModelChip(ManualClock& clock, MonoNs first_sample_ns, MonoNs period_ns, MonoNs read_ns)
      : clock_(clock), first_(first_sample_ns), period_(period_ns), read_ns_(read_ns) {}

  void set_fsync_level(bool high) {
    if (high) {
      highs_.push_back({clock_.now(), -1});
    } else if (!highs_.empty()) {
      highs_.back().to = clock_.now();
    }
  }

  SensorReadStatus read(SensorRead& out) noexcept override {
    const MonoNs r = clock_.now();
    const MonoNs j = (r - first_) / period_;
    const MonoNs sample = first_ + j * period_;
    const MonoNs previous = sample - period_;
    out.fsync_tag = 0;
    for (const Interval& h : highs_) {
      if (h.from <= sample && (h.to < 0 || h.to > previous)) out.fsync_tag = 1;
    }
    clock_.advance(read_ns_);
    out.done_ns = clock_.now();
    return SensorReadStatus::kOk;
  }
  void service() noexcept override {}
  [[nodiscard]] bool healthy() const noexcept override { return true; }

 private:
  struct Interval {
    MonoNs from;
    MonoNs to;  ///< -1 while high
  };
  ManualClock& clock_;
  MonoNs first_;
  MonoNs period_;
  MonoNs read_ns_;
  std::vector<Interval> highs_;
};

struct TagCounts {
  int pairs = 0;
  int untagged_first = 0;
  int untagged_second = 0;
  std::uint64_t misaligned = 0;
};

// 25 phases of each chip's sample clock against the strobe (3 ms ticks = 3
// sample periods, so each phase holds for the run), 4 pairs each.
TagCounts run_phases(MonoNs pulse_width_ns, MonoNs read_delay_ns) {
  TagCounts counts;
  constexpr MonoNs kPeriod = 3 * kMs;
  for (int pa = 0; pa < 25; ++pa) {
    for (int pb = 0; pb < 25; ++pb) {
      ManualClock clock(kStart);
      LatchModelChip a(clock, kStart + pa * 40 * kUs + 10 * kUs + 13, kMs, 500 * kUs);
      LatchModelChip b(clock, kStart + pb * 40 * kUs + 10 * kUs + 29, kMs, 500 * kUs);
      auto line = std::make_unique<FakeGpioOutputLine>();
      line->add_listener([&a](bool level) { a.set_fsync_level(level); });
      line->add_listener([&b](bool level) { b.set_fsync_level(level); });
      GpioOutTrigger strobe(std::move(line), clock,
                            {.timing = {.period_ns = kPeriod, .first_tick_ns = kStart + 10 * kMs},
                             .pulse_width_ns = pulse_width_ns});
      SyncAcquisition acquisition(strobe, a, b, clock,
                                  {.read_delay_ns = read_delay_ns,
                                   .tick_timeout_ns = 20 * kMs,
                                   .tick_period_ns = kPeriod,
                                   .sample_period_ns = kMs});
      for (int k = 0; k < 4; ++k) {
        SamplePair pair;
        EXPECT_EQ(acquisition.next(pair), AcquireResult::kPair);
        EXPECT_EQ(pair.flags & (kPairOverrun | kPairAfterMissedTick), 0u);
        ++counts.pairs;
        counts.untagged_first += pair.fsync_tag[0] == 0 ? 1 : 0;
        counts.untagged_second += pair.fsync_tag[1] == 0 ? 1 : 0;
      }
      counts.misaligned += acquisition.counters().misaligned_pairs;
    }
  }
  return counts;
}

TEST(FsyncLatchModel, AStrobeHeldUntilTheFirstReadTagsBothChipsAtEveryPhase) {
  const SyncTimingPlan plan =
      plan_sync_timing({.tick_period_ns = 3 * kMs, .sample_period_ns = kMs, .read_ns = 500 * kUs});
  ASSERT_TRUE(plan.feasible) << plan.problem;
  const TagCounts counts = run_phases(plan.strobe_width_ns, plan.read_delay_ns);
  EXPECT_EQ(counts.pairs, 2500);
  EXPECT_EQ(counts.untagged_first, 0);
  EXPECT_EQ(counts.untagged_second, 0);
  EXPECT_EQ(counts.misaligned, 0u);
}

TEST(FsyncLatchModel, AFewMicrosecondStrobeLosesTheTagForEarlyPhases) {
  const SyncTimingPlan plan =
      plan_sync_timing({.tick_period_ns = 3 * kMs, .sample_period_ns = kMs, .read_ns = 500 * kUs});
  const TagCounts counts = run_phases(5 * kUs, plan.read_delay_ns);
  // Phases are 10 + 40 i us after the edge. The first read, at +1.04 ms, finds
  // the second sample after the strobe, which saw the pin low, when the chip
  // sampled 5..40 us after the edge: 1 phase in 25. The second read, at
  // +1.54 ms, does so for phases 5..540 us: 14 in 25.
  EXPECT_EQ(counts.untagged_first, 1 * 25 * 4);
  EXPECT_EQ(counts.untagged_second, 14 * 25 * 4);
  EXPECT_EQ(counts.misaligned, (1u * 25 + 24 * 14) * 4);
}

}  // namespace
}  // namespace omega
