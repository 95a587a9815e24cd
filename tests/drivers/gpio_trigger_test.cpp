// The periodic, gpio-out, gpio-in and fake triggers on a ManualClock, where
// every instant is exact, and stop() from another thread on the real clock.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include "clock/clock.hpp"
#include "gpio/fake_gpio.hpp"
#include "gpio/fake_trigger.hpp"
#include "gpio/gpio_in_trigger.hpp"
#include "gpio/gpio_out_trigger.hpp"
#include "gpio/tick_schedule.hpp"
#include "gpio/timer_trigger.hpp"
#include "gpio/trigger_modes.hpp"

namespace omega {
namespace {

constexpr MonoNs kStart = 1'000'000'000;
constexpr MonoNs kMs = 1'000'000;
constexpr MonoNs kUs = 1'000;

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// --- TickSchedule -------------------------------------------------------

TEST(TickSchedule, SkipsEveryDeadlineAlreadyPastAndLandsOnTheGrid) {
  TickSchedule s(kMs, 0);
  s.start(10 * kMs);
  EXPECT_EQ(s.skip_missed(10 * kMs), 0u);  // exactly on the deadline is on time
  EXPECT_EQ(s.skip_missed(10 * kMs + 1), 1u);
  EXPECT_EQ(s.next_deadline(), 11 * kMs);
  EXPECT_EQ(s.skip_missed(14 * kMs + 500 * kUs), 4u);  // 11, 12, 13, 14
  EXPECT_EQ(s.next_deadline(), 15 * kMs);
  EXPECT_EQ(s.next_index(), 5u);
  s.advance();
  EXPECT_EQ(s.next_deadline(), 16 * kMs);
  EXPECT_EQ(s.next_index(), 6u);
}

TEST(TickSchedule, LatenessWithinTheToleranceIsServedLateNotSkipped) {
  TickSchedule s(kMs, 300 * kUs);
  s.start(10 * kMs);
  EXPECT_EQ(s.skip_missed(10 * kMs + 300 * kUs), 0u);
  EXPECT_EQ(s.skip_missed(12 * kMs + 200 * kUs), 2u);  // 10 and 11 missed, 12 is 0.2 ms late
  EXPECT_EQ(s.next_deadline(), 12 * kMs);
}

// --- Timer trigger ------------------------------------------------------

TEST(TimerTrigger, TicksOnePeriodApartFromTheFirstWait) {
  ManualClock clock(kStart);
  TimerTrigger trigger(clock, {.period_ns = kMs});
  EXPECT_FALSE(trigger.hardware_synchronous());
  EXPECT_EQ(trigger.mode(), TriggerMode::kTimer);
  for (std::uint64_t k = 0; k < 5; ++k) {
    Tick tick;
    ASSERT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kTick);
    EXPECT_EQ(tick.index, k);
    EXPECT_EQ(tick.t_ns, kStart + static_cast<MonoNs>(k + 1) * kMs);
    EXPECT_EQ(tick.missed, 0u);
    EXPECT_EQ(clock.now(), tick.t_ns);
  }
}

TEST(TimerTrigger, ADitheredTickFallsWithinTheDitherAfterItsDeadlineAndIsNotMissed) {
  ManualClock clock(kStart);
  constexpr MonoNs kDither = 1 * kMs;
  TimerTrigger trigger(clock, {.period_ns = 5 * kMs, .dither_ns = kDither});
  std::vector<MonoNs> offsets;
  double sum = 0.0;
  for (std::uint64_t k = 0; k < 400; ++k) {
    Tick tick;
    // Waits that end before the dithered tick: timeouts, never a miss.
    while (trigger.wait(tick, 300 * kUs) == WaitResult::kTimeout) {
    }
    ASSERT_EQ(tick.index, k);
    ASSERT_EQ(tick.missed, 0u);
    const MonoNs offset = tick.t_ns - (kStart + static_cast<MonoNs>(k + 1) * 5 * kMs);
    ASSERT_GE(offset, 0);
    ASSERT_LT(offset, kDither);
    offsets.push_back(offset);
    sum += static_cast<double>(offset);
  }
  // Spread over the span (mean half of it), and the same in every run.
  EXPECT_NEAR(sum / 400.0, 0.5 * kDither, 0.05 * kDither);
  ManualClock again(kStart);
  TimerTrigger twin(again, {.period_ns = 5 * kMs, .dither_ns = kDither});
  Tick tick;
  ASSERT_EQ(twin.wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.t_ns - (kStart + 5 * kMs), offsets[0]);
  EXPECT_THROW(TimerTrigger(clock, {.period_ns = 5 * kMs, .dither_ns = 5 * kMs}),
               std::invalid_argument);
}

TEST(TimerTrigger, APastDeadlineCountsMissedTicksInsteadOfBursting) {
  ManualClock clock(kStart);
  TimerTrigger trigger(clock, {.period_ns = kMs});
  Tick tick;
  ASSERT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kTick);  // index 0 at +1 ms
  clock.advance(3 * kMs + 500 * kUs);                          // now +4.5 ms: 2, 3, 4 passed
  ASSERT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.index, 4u);
  EXPECT_EQ(tick.missed, 3u);
  EXPECT_EQ(tick.t_ns, kStart + 5 * kMs);
  ASSERT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.index, 5u);
  EXPECT_EQ(tick.missed, 0u);
  EXPECT_EQ(tick.t_ns, kStart + 6 * kMs);
}

TEST(TimerTrigger, LatenessToleranceFiresLateOnce) {
  ManualClock clock(kStart);
  TimerTrigger trigger(clock, {.period_ns = kMs, .max_lateness_ns = 600 * kUs});
  Tick tick;
  ASSERT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kTick);  // +1 ms
  clock.advance(3 * kMs + 500 * kUs);                          // +4.5 ms: +4 ms is 0.5 ms late
  ASSERT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.index, 3u);
  EXPECT_EQ(tick.missed, 2u);
  EXPECT_EQ(tick.t_ns, kStart + 4 * kMs + 500 * kUs);  // fired at once, late
  ASSERT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.t_ns, kStart + 5 * kMs);  // and back on the grid
}

TEST(TimerTrigger, TimeoutReturnsAfterExactlyTheTimeoutAndKeepsTheGrid) {
  ManualClock clock(kStart);
  TimerTrigger trigger(clock, {.period_ns = 10 * kMs});
  Tick tick;
  EXPECT_EQ(trigger.wait(tick, 3 * kMs), WaitResult::kTimeout);
  EXPECT_EQ(clock.now(), kStart + 3 * kMs);
  ASSERT_EQ(trigger.wait(tick, 20 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.t_ns, kStart + 10 * kMs);
  EXPECT_EQ(tick.missed, 0u);
}

TEST(TimerTrigger, FirstTickAtAConfiguredInstant) {
  ManualClock clock(kStart);
  TimerTrigger trigger(clock, {.period_ns = kMs, .first_tick_ns = kStart + 250 * kUs});
  Tick tick;
  ASSERT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.t_ns, kStart + 250 * kUs);
  ASSERT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.t_ns, kStart + 1250 * kUs);
}

TEST(TimerTrigger, StopBeforeWaitReturnsStoppedWithoutSleeping) {
  ManualClock clock(kStart);
  TimerTrigger trigger(clock, {.period_ns = kMs});
  trigger.stop();
  Tick tick;
  EXPECT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kStopped);
  EXPECT_EQ(clock.now(), kStart);
}

TEST(TimerTrigger, RejectsABadPeriodNamingTheKey) {
  ManualClock clock(kStart);
  const std::string m = message_of([&] { TimerTrigger t(clock, {.period_ns = 0}); });
  EXPECT_NE(m.find("rate_hz"), std::string::npos) << m;
  EXPECT_THROW(TimerTrigger(clock, {.period_ns = kMs, .max_lateness_ns = kMs}),
               std::invalid_argument);
}

// --- gpio-out trigger ---------------------------------------------------

struct LevelChange {
  MonoNs t_ns;
  bool level;
  bool operator==(const LevelChange&) const = default;
};

struct StrobeRig {
  explicit StrobeRig(MonoNs period, MonoNs pulse) : clock(kStart) {
    auto owned = std::make_unique<FakeGpioOutputLine>("fsync strobe");
    line = owned.get();
    line->add_listener([this](bool level) { changes.push_back({clock.now(), level}); });
    trigger = std::make_unique<GpioOutTrigger>(
        std::move(owned), clock,
        GpioOutTriggerConfig{.timing = {.period_ns = period}, .pulse_width_ns = pulse});
  }
  ManualClock clock;
  FakeGpioOutputLine* line = nullptr;
  std::vector<LevelChange> changes;
  std::unique_ptr<GpioOutTrigger> trigger;
};

TEST(FakePwmEdgeInput, EachRisingEdgeComesWithAStampAtMostTheLatencyLate) {
  ManualClock clock(1'000'000'000);
  const PwmWaveform wave{
      .first_rise_ns = 1'010'000'000, .period_ns = 20'000'000, .high_ns = 100'000};
  FakePwmEdgeInput input(clock, wave, 20'000, 7);
  std::vector<MonoNs> lags;
  for (std::int64_t k = 0; k < 200; ++k) {
    GpioEdgeEvent edge;
    ASSERT_EQ(input.wait(edge, 30'000'000), GpioWaitResult::kEdge);
    EXPECT_TRUE(edge.rising);
    EXPECT_EQ(clock.now(), edge.t_ns) << "delivered when stamped";
    lags.push_back(edge.t_ns - wave.rise(k));
  }
  const auto [low, high] = std::minmax_element(lags.begin(), lags.end());
  EXPECT_GE(*low, 0);
  EXPECT_LT(*high, 20'000);
  EXPECT_GT(*high - *low, 10'000) << "the stamps' latency varies as an interrupt's does";
  // The same seed stamps the same edges the same way.
  ManualClock again(1'000'000'000);
  FakePwmEdgeInput twin(again, wave, 20'000, 7);
  GpioEdgeEvent edge;
  ASSERT_EQ(twin.wait(edge, 30'000'000), GpioWaitResult::kEdge);
  EXPECT_EQ(edge.t_ns - wave.rise(0), lags[0]);
  // No edge within the timeout: a timeout, the clock at its end.
  const MonoNs before = again.now();
  EXPECT_EQ(twin.wait(edge, 1'000'000), GpioWaitResult::kTimeout);
  EXPECT_EQ(again.now(), before + 1'000'000);
}

TEST(FakePwmEdgeInput, EdgesNobodyReadBeyondTheKernelsQueueAreDropped) {
  ManualClock clock(0);
  FakePwmEdgeInput input(
      clock, {.first_rise_ns = 1'000'000, .period_ns = 1'000'000, .high_ns = 100'000}, 0, 1);
  clock.advance(40'500'000);  // 40 edges while nobody reads
  std::vector<MonoNs> got;
  GpioEdgeEvent edge;
  while (input.wait(edge, 0) == GpioWaitResult::kEdge) got.push_back(edge.t_ns);
  ASSERT_EQ(got.size(), FakeGpioEdgeInput::kKernelV1QueueCapacity);
  EXPECT_EQ(got.front(), 1'000'000);
  EXPECT_EQ(input.dropped(), 40u - FakeGpioEdgeInput::kKernelV1QueueCapacity);
  ASSERT_EQ(input.wait(edge, 2'000'000), GpioWaitResult::kEdge);
  EXPECT_EQ(edge.t_ns, 41'000'000) << "the next edge after the drops";
  input.interrupt();
  EXPECT_EQ(input.wait(edge, 2'000'000), GpioWaitResult::kInterrupted);
}

TEST(GpioOutTrigger, PulsesTheLineAtEachDeadlineForTheConfiguredWidth) {
  StrobeRig rig(kMs, 300 * kUs);
  EXPECT_TRUE(rig.trigger->hardware_synchronous());
  EXPECT_EQ(rig.trigger->mode(), TriggerMode::kGpioOut);
  for (std::uint64_t k = 0; k < 3; ++k) {
    Tick tick;
    ASSERT_EQ(rig.trigger->wait(tick, 10 * kMs), WaitResult::kTick);
    const MonoNs deadline = kStart + static_cast<MonoNs>(k + 1) * kMs;
    EXPECT_EQ(tick.index, k);
    EXPECT_EQ(tick.t_ns, deadline);                    // the strobe instant
    EXPECT_EQ(rig.clock.now(), deadline + 300 * kUs);  // wait() returns once the pulse is over
    EXPECT_FALSE(rig.line->level());
  }
  const std::vector<LevelChange> expected{
      {kStart + 1 * kMs, true}, {kStart + 1 * kMs + 300 * kUs, false},
      {kStart + 2 * kMs, true}, {kStart + 2 * kMs + 300 * kUs, false},
      {kStart + 3 * kMs, true}, {kStart + 3 * kMs + 300 * kUs, false}};
  EXPECT_EQ(rig.changes, expected);
  EXPECT_EQ(rig.line->changes(), 6u);
}

TEST(GpioOutTrigger, MissedDeadlinesAreNotStrobed) {
  StrobeRig rig(kMs, 10 * kUs);
  Tick tick;
  ASSERT_EQ(rig.trigger->wait(tick, 10 * kMs), WaitResult::kTick);
  rig.clock.advance(2 * kMs + 500 * kUs);  // the deadlines at +2 and +3 ms pass unseen
  ASSERT_EQ(rig.trigger->wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.index, 3u);
  EXPECT_EQ(tick.missed, 2u);
  EXPECT_EQ(tick.t_ns, kStart + 4 * kMs);
  ASSERT_EQ(rig.changes.size(), 4u);  // two pulses, none for the missed ticks
  EXPECT_EQ(rig.changes[2], (LevelChange{kStart + 4 * kMs, true}));
}

TEST(GpioOutTrigger, ARefusedStrobeIsAnErrorAndTheTickCountsAsMissed) {
  StrobeRig rig(kMs, 10 * kUs);
  rig.line->fail_next_sets(1);
  Tick tick;
  EXPECT_EQ(rig.trigger->wait(tick, 10 * kMs), WaitResult::kError);
  EXPECT_EQ(rig.trigger->strobe_failures(), 1u);
  EXPECT_TRUE(rig.changes.empty());
  ASSERT_EQ(rig.trigger->wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.index, 1u);
  EXPECT_EQ(tick.missed, 1u);
  EXPECT_EQ(tick.t_ns, kStart + 2 * kMs);
}

TEST(GpioOutTrigger, RejectsAPulseThatDoesNotFitThePeriod) {
  ManualClock clock(kStart);
  for (const MonoNs pulse : {MonoNs{0}, MonoNs{-5}, kMs, 2 * kMs}) {
    const std::string m = message_of([&] {
      GpioOutTrigger t(std::make_unique<FakeGpioOutputLine>(), clock,
                       {.timing = {.period_ns = kMs}, .pulse_width_ns = pulse});
    });
    EXPECT_NE(m.find("pulse_width_us"), std::string::npos) << pulse << ": " << m;
  }
}

TEST(GpioOutTrigger, LeavesTheLineLowWhenDestroyed) {
  ManualClock clock(kStart);
  auto owned = std::make_unique<FakeGpioOutputLine>("strobe", /*initial_high=*/true);
  std::vector<bool> levels;
  owned->add_listener([&](bool level) { levels.push_back(level); });
  {
    GpioOutTrigger t(std::move(owned), clock, {.timing = {.period_ns = kMs}, .pulse_width_ns = 5});
  }
  EXPECT_EQ(levels,
            std::vector<bool>{false});  // driven low at construction, already low at the end
}

// --- gpio-in trigger ----------------------------------------------------

struct EdgeRig {
  explicit EdgeRig(GpioEdge edge, MonoNs expected_period, bool fsync_wired = true) : clock(kStart) {
    auto owned = std::make_unique<FakeGpioEdgeInput>(clock, edge);
    input = owned.get();
    trigger = std::make_unique<GpioInTrigger>(
        std::move(owned),
        GpioInTriggerConfig{.expected_period_ns = expected_period, .fsync_wired = fsync_wired});
  }
  ManualClock clock;
  FakeGpioEdgeInput* input = nullptr;
  std::unique_ptr<GpioInTrigger> trigger;
};

TEST(GpioInTrigger, EachRequestedEdgeIsATickWithTheKernelTimestamp) {
  EdgeRig rig(GpioEdge::kRising, kMs);
  for (int k = 1; k <= 4; ++k) {
    rig.input->schedule_edge(kStart + k * kMs + 7, true);
    rig.input->schedule_edge(kStart + k * kMs + 400 * kUs, false);  // not requested: never seen
  }
  EXPECT_TRUE(rig.trigger->hardware_synchronous());
  EXPECT_EQ(rig.trigger->mode(), TriggerMode::kGpioIn);
  for (std::uint64_t k = 0; k < 4; ++k) {
    Tick tick;
    ASSERT_EQ(rig.trigger->wait(tick, 10 * kMs), WaitResult::kTick);
    EXPECT_EQ(tick.index, k);
    EXPECT_EQ(tick.t_ns, kStart + static_cast<MonoNs>(k + 1) * kMs + 7);
    EXPECT_EQ(tick.missed, 0u);
  }
  Tick tick;
  EXPECT_EQ(rig.trigger->wait(tick, 2 * kMs), WaitResult::kTimeout);
}

TEST(GpioInTrigger, BothEdgesAreTicks) {
  EdgeRig rig(GpioEdge::kBoth, 500 * kUs);
  rig.input->schedule_edge(kStart + 1 * kMs, true);
  rig.input->schedule_edge(kStart + 1500 * kUs, false);
  rig.input->schedule_edge(kStart + 2 * kMs, true);
  std::vector<MonoNs> times;
  Tick tick;
  while (rig.trigger->wait(tick, 5 * kMs) == WaitResult::kTick) times.push_back(tick.t_ns);
  EXPECT_EQ(times, (std::vector<MonoNs>{kStart + kMs, kStart + 1500 * kUs, kStart + 2 * kMs}));
}

TEST(GpioInTrigger, AGapInTheStampsCountsTheLostEdges) {
  EdgeRig rig(GpioEdge::kRising, kMs);
  for (const int k : {1, 2, 3, 6, 7}) rig.input->schedule_edge(kStart + k * kMs + 20 * kUs, true);
  std::vector<std::pair<std::uint64_t, std::uint64_t>> seen;  // (index, missed)
  Tick tick;
  while (rig.trigger->wait(tick, 5 * kMs) == WaitResult::kTick)
    seen.emplace_back(tick.index, tick.missed);
  const std::vector<std::pair<std::uint64_t, std::uint64_t>> expected{
      {0, 0}, {1, 0}, {2, 0}, {5, 2}, {6, 0}};
  EXPECT_EQ(seen, expected);
}

TEST(GpioInTrigger, JitterBelowHalfAPeriodIsNotALoss) {
  EdgeRig rig(GpioEdge::kRising, kMs);
  rig.input->schedule_edge(kStart + 1 * kMs, true);
  rig.input->schedule_edge(kStart + 2 * kMs + 450 * kUs, true);  // 1.45 periods late
  rig.input->schedule_edge(kStart + 3 * kMs + 100 * kUs, true);
  Tick tick;
  std::uint64_t missed = 0;
  while (rig.trigger->wait(tick, 5 * kMs) == WaitResult::kTick) missed += tick.missed;
  EXPECT_EQ(missed, 0u);
}

TEST(GpioInTrigger, QueuedEdgesAreDrainedToTheNewestNotReplayed) {
  EdgeRig rig(GpioEdge::kRising, kMs);
  rig.input->schedule_edges(kStart + kMs, kMs, 8, true);
  rig.clock.advance(5 * kMs + 500 * kUs);  // edges 1..5 ms queued while busy
  Tick tick;
  ASSERT_EQ(rig.trigger->wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.t_ns, kStart + 5 * kMs);
  EXPECT_EQ(tick.index, 4u);
  EXPECT_EQ(tick.missed, 4u);
  ASSERT_EQ(rig.trigger->wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.t_ns, kStart + 6 * kMs);
  EXPECT_EQ(tick.index, 5u);
  EXPECT_EQ(tick.missed, 0u);
}

TEST(GpioInTrigger, EdgesDroppedByAFullKernelQueueAreRecoveredFromTiming) {
  EdgeRig rig(GpioEdge::kRising, kMs);
  rig.input->schedule_edges(kStart + kMs, kMs, 30, true);
  rig.clock.advance(20 * kMs + 500 * kUs);  // 20 edges arrive, the queue keeps 16
  Tick tick;
  ASSERT_EQ(rig.trigger->wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(rig.input->dropped(), 4u);
  EXPECT_EQ(tick.t_ns, kStart + 16 * kMs);  // the newest edge the queue kept
  EXPECT_EQ(tick.index, 15u);
  EXPECT_EQ(tick.missed, 15u);
  ASSERT_EQ(rig.trigger->wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.t_ns, kStart + 21 * kMs);  // 17..20 were dropped: a 5-period gap
  EXPECT_EQ(tick.index, 20u);
  EXPECT_EQ(tick.missed, 4u);
}

TEST(GpioInTrigger, WithoutAnExpectedPeriodGapsAreNotJudged) {
  EdgeRig rig(GpioEdge::kRising, 0);
  rig.input->schedule_edge(kStart + 1 * kMs, true);
  rig.input->schedule_edge(kStart + 9 * kMs, true);
  Tick tick;
  ASSERT_EQ(rig.trigger->wait(tick, 20 * kMs), WaitResult::kTick);
  ASSERT_EQ(rig.trigger->wait(tick, 20 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.index, 1u);
  EXPECT_EQ(tick.missed, 0u);
}

TEST(GpioInTrigger, StopInterruptsAndErrorsPassThrough) {
  EdgeRig rig(GpioEdge::kRising, kMs, /*fsync_wired=*/false);
  EXPECT_FALSE(rig.trigger->hardware_synchronous());
  rig.input->schedule_edge(kStart + kMs, true);
  rig.input->fail_next_wait();
  Tick tick;
  EXPECT_EQ(rig.trigger->wait(tick, 10 * kMs), WaitResult::kError);
  rig.trigger->stop();
  EXPECT_EQ(rig.trigger->wait(tick, 10 * kMs), WaitResult::kStopped);
  EXPECT_EQ(rig.input->pending(), 1u);
}

// --- FakeTrigger --------------------------------------------------------

TEST(FakeTrigger, TicksExactlyOnItsGrid) {
  ManualClock clock(kStart);
  FakeTrigger trigger(clock, {.period_ns = 2 * kMs});
  for (std::uint64_t k = 0; k < 4; ++k) {
    Tick tick;
    ASSERT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kTick);
    EXPECT_EQ(tick.index, k);
    EXPECT_EQ(tick.t_ns, kStart + static_cast<MonoNs>(k + 1) * 2 * kMs);
    EXPECT_EQ(clock.now(), tick.t_ns);
  }
  EXPECT_EQ(trigger.delivered(), 4u);
}

TEST(FakeTrigger, JitterIsBoundedDeterministicAndUsed) {
  ManualClock a_clock(kStart);
  ManualClock b_clock(kStart);
  ManualClock c_clock(kStart);
  const FakeTriggerConfig config{.period_ns = kMs, .jitter_ns = 100 * kUs, .seed = 7};
  FakeTrigger a(a_clock, config);
  FakeTrigger b(b_clock, config);
  FakeTriggerConfig other = config;
  other.seed = 8;
  FakeTrigger c(c_clock, other);
  MonoNs largest = 0;
  int differ = 0;
  for (std::uint64_t k = 0; k < 200; ++k) {
    Tick ta, tb, tc;
    ASSERT_EQ(a.wait(ta, 10 * kMs), WaitResult::kTick);
    ASSERT_EQ(b.wait(tb, 10 * kMs), WaitResult::kTick);
    ASSERT_EQ(c.wait(tc, 10 * kMs), WaitResult::kTick);
    const MonoNs offset = ta.t_ns - (kStart + static_cast<MonoNs>(k + 1) * kMs);
    EXPECT_LE(std::abs(offset), 100 * kUs);
    largest = std::max(largest, std::abs(offset));
    EXPECT_EQ(ta.t_ns, tb.t_ns);
    EXPECT_EQ(ta.missed, 0u);
    differ += ta.t_ns != tc.t_ns ? 1 : 0;
  }
  EXPECT_GT(largest, 90 * kUs);  // the whole band is used
  EXPECT_GT(differ, 190);        // another seed gives other offsets
}

TEST(FakeTrigger, DroppedTicksAreReportedAsMissed) {
  ManualClock clock(kStart);
  FakeTrigger trigger(clock, {.period_ns = kMs});
  trigger.drop_ticks(2, 3);
  std::vector<std::pair<std::uint64_t, std::uint64_t>> seen;
  Tick tick;
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kTick);
    seen.emplace_back(tick.index, tick.missed);
  }
  const std::vector<std::pair<std::uint64_t, std::uint64_t>> expected{
      {0, 0}, {1, 0}, {5, 3}, {6, 0}};
  EXPECT_EQ(seen, expected);
  EXPECT_EQ(tick.t_ns, kStart + 7 * kMs);
}

TEST(FakeTrigger, AStallTimesWaitsOutAndLosesItsTicks) {
  ManualClock clock(kStart);
  FakeTrigger trigger(clock, {.period_ns = kMs});
  trigger.stall(kStart + 1500 * kUs, 10 * kMs);  // ticks due at +2 .. +11 ms never come
  Tick tick;
  ASSERT_EQ(trigger.wait(tick, 5 * kMs), WaitResult::kTick);  // +1 ms
  EXPECT_EQ(trigger.wait(tick, 5 * kMs), WaitResult::kTimeout);
  EXPECT_EQ(clock.now(), kStart + 6 * kMs);
  ASSERT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.t_ns, kStart + 12 * kMs);
  EXPECT_EQ(tick.index, 11u);
  EXPECT_EQ(tick.missed, 10u);
}

TEST(FakeTrigger, ALateCallerMissesTicksLikeTheRealTimer) {
  ManualClock clock(kStart);
  FakeTrigger trigger(clock, {.period_ns = kMs});
  Tick tick;
  ASSERT_EQ(trigger.wait(tick, 5 * kMs), WaitResult::kTick);
  clock.advance(1500 * kUs);
  ASSERT_EQ(trigger.wait(tick, 5 * kMs), WaitResult::kTick);
  EXPECT_EQ(tick.index, 2u);
  EXPECT_EQ(tick.missed, 1u);
}

TEST(FakeTrigger, StopAfterAndTheTickHook) {
  ManualClock clock(kStart);
  FakeTrigger trigger(
      clock, {.period_ns = kMs, .hardware_synchronous = false, .mode = TriggerMode::kTimer});
  EXPECT_FALSE(trigger.hardware_synchronous());
  EXPECT_EQ(trigger.mode(), TriggerMode::kTimer);
  std::vector<std::pair<std::uint64_t, MonoNs>> hooked;
  trigger.on_tick([&](const Tick& t) { hooked.emplace_back(t.index, clock.now()); });
  trigger.stop_after(3);
  Tick tick;
  int ticks = 0;
  while (trigger.wait(tick, 10 * kMs) == WaitResult::kTick) ++ticks;
  EXPECT_EQ(ticks, 3);
  ASSERT_EQ(hooked.size(), 3u);
  EXPECT_EQ(hooked[2], (std::pair<std::uint64_t, MonoNs>{2, kStart + 3 * kMs}));
  EXPECT_EQ(trigger.wait(tick, 10 * kMs), WaitResult::kStopped);
}

TEST(FakeTrigger, RejectsJitterThatCouldReorderTicks) {
  ManualClock clock(kStart);
  EXPECT_THROW(FakeTrigger(clock, {.period_ns = kMs, .jitter_ns = kMs / 2}), std::invalid_argument);
}

// --- names --------------------------------------------------------------

TEST(TriggerNames, ParseIsTheInverseOfToString) {
  for (const TriggerMode mode :
       {TriggerMode::kGpioOut, TriggerMode::kGpioIn, TriggerMode::kTimer}) {
    EXPECT_EQ(parse_trigger_mode(to_string(mode)), mode);
  }
  EXPECT_EQ(to_string(TriggerMode::kGpioOut), "gpio-out");
  EXPECT_FALSE(parse_trigger_mode("gpio_out").has_value());
  for (const GpioEdge edge : {GpioEdge::kRising, GpioEdge::kFalling, GpioEdge::kBoth}) {
    EXPECT_EQ(parse_gpio_edge(to_string(edge)), edge);
  }
  EXPECT_FALSE(parse_gpio_edge("up").has_value());
}

// --- stop() from another thread on the real clock -------------------------

// The period is far longer than the wait bound asserted, so only stop() can
// end these waits in time; the bound is loose (1 s against the 5 ms poll) to
// stay deterministic on a loaded machine.
template <typename MakeTrigger>
void expect_stop_wakes_wait(MakeTrigger make) {
  MonotonicClock clock;
  std::unique_ptr<Trigger> trigger = make(clock);
  const MonoNs start = clock.now();
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    trigger->stop();
  });
  Tick tick;
  const WaitResult result = trigger->wait(tick, 30 * kNsPerSecond);
  const MonoNs waited = clock.now() - start;
  stopper.join();
  EXPECT_EQ(result, WaitResult::kStopped);
  EXPECT_GE(waited, 40 * kMs);
  EXPECT_LT(waited, 1 * kNsPerSecond);
  EXPECT_EQ(trigger->wait(tick, kMs), WaitResult::kStopped);
}

TEST(TriggerStopOnRealClock, StopWakesABlockedTimerWait) {
  expect_stop_wakes_wait([](Clock& clock) -> std::unique_ptr<Trigger> {
    return std::make_unique<TimerTrigger>(clock, PeriodicTiming{.period_ns = 20 * kNsPerSecond});
  });
}

TEST(TriggerStopOnRealClock, StopWakesABlockedGpioOutWait) {
  expect_stop_wakes_wait([](Clock& clock) -> std::unique_ptr<Trigger> {
    return std::make_unique<GpioOutTrigger>(
        std::make_unique<FakeGpioOutputLine>(), clock,
        GpioOutTriggerConfig{.timing = {.period_ns = 20 * kNsPerSecond},
                             .pulse_width_ns = 10 * kUs});
  });
}

TEST(TriggerStopOnRealClock, TimerTicksOnTheRealClockAreOnTheGrid) {
  MonotonicClock clock;
  const MonoNs first = clock.now() + 5 * kMs;
  TimerTrigger trigger(clock, {.period_ns = 2 * kMs, .first_tick_ns = first});
  Tick tick;
  std::uint64_t missed = 0;
  for (int k = 0; k < 5; ++k) {
    ASSERT_EQ(trigger.wait(tick, kNsPerSecond), WaitResult::kTick);
    // Never early; a late wake (scheduling) only shows in t_ns, the grid is kept.
    EXPECT_GE(tick.t_ns, first + static_cast<MonoNs>(tick.index) * 2 * kMs);
    missed += tick.missed;
  }
  EXPECT_EQ(tick.index, 4u + missed);  // every index accounted for, delivered or missed
}

}  // namespace
}  // namespace omega
