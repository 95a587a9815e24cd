// The libgpiod backend and the triggers against the kernel's GPIO character
// device, on a gpio-sim chip whose lines are driven and watched through sysfs.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "clock/clock.hpp"
#include "gpio/gpio_errors.hpp"
#include "gpio/gpio_line.hpp"
#include "gpio/trigger_factory.hpp"
#include "kernel_guest.hpp"

namespace omega {
namespace {

using kernel_test::gpio_chip;
using kernel_test::gpio_line_sysfs;
using kernel_test::kEdgeOffset;
using kernel_test::kStrobeOffset;

MonoNs now_ns() {
  MonotonicClock clock;
  return clock.now();
}

GpioLineSpec line_named(const std::string& name) {
  GpioLineSpec spec;
  spec.chip = gpio_chip();
  spec.line = name;
  spec.consumer = "omega-kernel-test";
  return spec;
}

struct LevelChange {
  MonoNs t_ns;
  int level;
};

/// Polls a gpio-sim line's sysfs `value` and records each change it sees.
class LevelWatcher {
 public:
  explicit LevelWatcher(std::string path) : path_(std::move(path)) {
    thread_ = std::thread([this] {
      int last = kernel_test::read_sysfs_level(path_);
      while (!stop_) {
        const int level = kernel_test::read_sysfs_level(path_);
        if (level != last) changes_.push_back({now_ns(), level});
        last = level;
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
    });
  }
  std::vector<LevelChange> stop() {
    stop_ = true;
    thread_.join();
    return changes_;
  }

 private:
  std::string path_;
  std::atomic<bool> stop_{false};
  std::vector<LevelChange> changes_;
  std::thread thread_;
};

// 40 ms strobes every 100 ms: long enough that a watcher in an emulated
// machine on a busy host still sees each one.
constexpr MonoNs kPeriodNs = 100'000'000;
constexpr MonoNs kWidthNs = 40'000'000;

TEST(KernelGpio, GpioOutStrobeIsTheLineLevelTheKernelSees) {
  const std::string value_path = gpio_line_sysfs(kStrobeOffset) + "/value";
  MonotonicClock clock;
  TriggerSpec spec;
  spec.mode = TriggerMode::kGpioOut;
  spec.period_ns = kPeriodNs;
  spec.pulse_width_ns = kWidthNs;
  spec.max_lateness_ns = 40'000'000;
  spec.line = line_named("strobe");
  auto trigger = make_trigger(spec, clock);
  EXPECT_EQ(kernel_test::read_sysfs_level(value_path), 0) << "the strobe starts idle";

  LevelWatcher watcher(value_path);
  constexpr int kTicks = 10;
  std::vector<MonoNs> ticks;
  for (int i = 0; i < kTicks; ++i) {
    Tick tick;
    ASSERT_EQ(trigger->wait(tick, 1'000'000'000), WaitResult::kTick);
    ticks.push_back(tick.t_ns);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  const std::vector<LevelChange> changes = watcher.stop();

  // Every strobe seen as one rise and one fall: the line is never high
  // before its tick, never low again before the pulse width has passed,
  // and low before the next tick. (Seen late, by a watcher the emulated
  // machine ran late, is allowed: the bounds are the ones the kernel's
  // level must keep whatever the watcher's timing.)
  ASSERT_EQ(changes.size(), 2u * kTicks);
  constexpr MonoNs kStampSlack = 1'000'000;  // the tick is the middle of the set-high call
  for (int i = 0; i < kTicks; ++i) {
    const LevelChange& rise = changes[2 * i];
    const LevelChange& fall = changes[2 * i + 1];
    EXPECT_EQ(rise.level, 1);
    EXPECT_EQ(fall.level, 0);
    EXPECT_GE(rise.t_ns, ticks[i] - kStampSlack) << "strobe " << i;
    EXPECT_GE(fall.t_ns, ticks[i] + kWidthNs - kStampSlack) << "strobe " << i;
    if (i + 1 < kTicks) {
      EXPECT_LT(fall.t_ns, ticks[i + 1] + kStampSlack) << "strobe " << i;
    }
  }
  trigger.reset();
  EXPECT_EQ(kernel_test::read_sysfs_level(value_path), 0) << "the strobe is left idle";
}

TEST(KernelGpio, GpioInEdgesArriveStampedAndNoneIsLost) {
  const std::string pull_path = gpio_line_sysfs(kEdgeOffset) + "/pull";
  kernel_test::write_sysfs(pull_path, "pull-down");
  MonotonicClock clock;
  TriggerSpec spec;
  spec.mode = TriggerMode::kGpioIn;
  // No expected period: a late writer thread must not read as a lost edge.
  // Every edge made is then counted below, and the kernel loses none.
  spec.period_ns = 0;
  spec.edge = GpioEdge::kRising;
  spec.line = line_named("edge");
  auto trigger = make_trigger(spec, clock);

  // 25 rising edges at 25 Hz, each time of writing noted around the write.
  constexpr int kEdges = 25;
  std::vector<std::pair<MonoNs, MonoNs>> written(kEdges);
  std::thread driver([&] {
    for (int i = 0; i < kEdges; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      written[i].first = now_ns();
      kernel_test::write_sysfs(pull_path, "pull-up");
      written[i].second = now_ns();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      kernel_test::write_sysfs(pull_path, "pull-down");
    }
  });
  std::vector<Tick> ticks;
  for (int i = 0; i < kEdges; ++i) {
    Tick tick;
    const WaitResult result = trigger->wait(tick, 2'000'000'000);
    if (result != WaitResult::kTick) break;
    ticks.push_back(tick);
  }
  driver.join();

  ASSERT_EQ(ticks.size(), static_cast<std::size_t>(kEdges));
  for (int i = 0; i < kEdges; ++i) {
    EXPECT_EQ(ticks[i].missed, 0u) << "edge " << i;
    // The kernel stamps the edge after the write began (its IRQ may run a
    // little after the write returns, from the simulator's irq_work).
    EXPECT_GE(ticks[i].t_ns, written[i].first) << "edge " << i;
    EXPECT_LE(ticks[i].t_ns, written[i].second + 5'000'000) << "edge " << i;
    if (i > 0) {
      EXPECT_GT(ticks[i].t_ns, ticks[i - 1].t_ns);
      EXPECT_EQ(ticks[i].index, ticks[i - 1].index + 1);
    }
  }
  Tick none;
  EXPECT_EQ(trigger->wait(none, 100'000'000), WaitResult::kTimeout);
}

TEST(KernelGpio, ALineHeldByAnotherConsumerIsNamedWithItsHolder) {
  auto first = open_gpio_edge_input(line_named("edge"), GpioEdge::kRising);
  GpioLineSpec again = line_named("edge");
  again.consumer = "second";
  try {
    auto second = open_gpio_edge_input(again, GpioEdge::kRising);
    FAIL() << "the kernel gave one line to two consumers";
  } catch (const GpioLineError& error) {
    EXPECT_EQ(error.kind(), GpioErrorKind::kBusy);
    EXPECT_NE(std::string(error.what()).find("omega-kernel-test"), std::string::npos)
        << error.what();
  }
}

TEST(KernelGpio, AnUnknownLineNameIsRefused) {
  try {
    auto line = open_gpio_output(line_named("GPIO99"));
    FAIL() << "found a line that gpio-sim does not have";
  } catch (const GpioLineError& error) {
    EXPECT_EQ(error.kind(), GpioErrorKind::kNoLine) << error.what();
  }
}

}  // namespace
}  // namespace omega
