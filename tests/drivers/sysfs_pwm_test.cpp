// The sysfs PWM channel against a directory laid out as the kernel's PWM
// class is (Documentation/ABI/testing/sysfs-class-pwm), the kernel's part
// played by the test: the order of the writes, the export and its wait,
// the check that a sandboxed daemon makes instead of programming, the
// errors' fixes, and a PWM trigger that stops its strobe when it goes.
#include "gpio/sysfs_pwm.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "clock/clock.hpp"
#include "gpio/fake_gpio.hpp"
#include "gpio/gpio_in_trigger.hpp"
#include "gpio/pwm_trigger.hpp"

namespace omega {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr MonoNs kPeriod = 20'382'000;
constexpr MonoNs kHigh = 100'000;

std::string slurp(const fs::path& file) {
  std::ifstream in(file);
  std::string text;
  std::getline(in, text);
  return text;
}

void put(const fs::path& file, const std::string& text) {
  std::ofstream(file) << text << "\n";
}

/// /sys/class/pwm with one chip of two channels.
class PwmClass : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("omega-pwm-" + std::to_string(::getpid()) + "-" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(chip());
    put(chip() / "npwm", "2");
    put(chip() / "export", "");
    put(chip() / "unexport", "");
  }
  void TearDown() override { fs::remove_all(root_); }

  [[nodiscard]] fs::path chip() const { return root_ / "pwmchip0"; }
  [[nodiscard]] fs::path channel() const { return chip() / "pwm0"; }
  /// What the kernel makes when channel 0 is exported.
  void make_channel(const std::string& enable = "0", MonoNs period = 0) const {
    fs::create_directories(channel());
    put(channel() / "period", std::to_string(period));
    put(channel() / "duty_cycle", "0");
    put(channel() / "polarity", "normal");
    put(channel() / "enable", enable);
  }
  [[nodiscard]] PwmSpec spec() const {
    return PwmSpec{.root = root_.string(),
                   .chip = "pwmchip0",
                   .channel = 0,
                   .period_ns = kPeriod,
                   .duty_ns = kHigh,
                   .export_wait_ns = 1'000'000'000};
  }

  fs::path root_;
};

TEST_F(PwmClass, ProgramsTheChannelAndStopsItWhenDone) {
  make_channel("1", 500);  // left running by someone else
  {
    const SysfsPwm pwm(spec(), PwmAccess::kProgram);
    EXPECT_EQ(slurp(channel() / "period"), std::to_string(kPeriod));
    EXPECT_EQ(slurp(channel() / "duty_cycle"), std::to_string(kHigh));
    EXPECT_EQ(slurp(channel() / "polarity"), "normal");
    EXPECT_EQ(slurp(channel() / "enable"), "1");
    EXPECT_EQ(pwm.period_ns(), kPeriod);
    EXPECT_EQ(pwm.duty_ns(), kHigh);
  }
  EXPECT_EQ(slurp(channel() / "enable"), "0") << "no strobe is left running";
  EXPECT_EQ(slurp(chip() / "unexport"), "") << "it did not export the channel";
}

TEST_F(PwmClass, ExportsAChannelAndWaitsForItsFiles) {
  // The kernel's part: the channel's files appear after the export is written.
  std::thread kernel([this] {
    for (int i = 0; i < 200 && slurp(chip() / "export") != "0"; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    make_channel();
  });
  {
    const SysfsPwm pwm(spec(), PwmAccess::kProgram);
    EXPECT_EQ(slurp(channel() / "enable"), "1");
  }
  kernel.join();
  EXPECT_EQ(slurp(chip() / "unexport"), "0") << "what it exported it unexports";
}

TEST_F(PwmClass, StartLeavesItRunningAndStopStopsIt) {
  make_channel();
  { const SysfsPwm pwm(spec(), PwmAccess::kStart); }
  EXPECT_EQ(slurp(channel() / "enable"), "1") << "--start-pwm leaves the strobe to omegad";
  { const SysfsPwm check(spec(), PwmAccess::kCheck); }
  EXPECT_EQ(slurp(channel() / "enable"), "1") << "a check changes nothing";
  stop_pwm(spec());
  EXPECT_EQ(slurp(channel() / "enable"), "0");
  EXPECT_EQ(slurp(chip() / "unexport"), "0");
}

TEST_F(PwmClass, ACheckRefusesAChannelThatDoesNotRunAsAsked) {
  make_channel("0", kPeriod);
  try {
    const SysfsPwm pwm(spec(), PwmAccess::kCheck);
    ADD_FAILURE() << "a stopped channel passed the check";
  } catch (const PwmError& error) {
    EXPECT_THAT(error.what(), HasSubstr("is not running"));
    EXPECT_THAT(error.what(), HasSubstr("--start-pwm"));
  }
  put(channel() / "enable", "1");
  put(channel() / "duty_cycle", std::to_string(kHigh));
  put(channel() / "period", "20000000");
  EXPECT_THAT([&] { const SysfsPwm pwm(spec(), PwmAccess::kCheck); },
              ::testing::ThrowsMessage<PwmError>(HasSubstr("runs with period 20000000 ns")));
  // The hardware's rounding to its clock is not a different period.
  put(channel() / "period", std::to_string(kPeriod - 8));
  const SysfsPwm pwm(spec(), PwmAccess::kCheck);
  EXPECT_EQ(pwm.period_ns(), kPeriod - 8);
}

TEST_F(PwmClass, AMissingChipOrChannelSaysHowToGetOne) {
  PwmSpec other = spec();
  other.chip = "pwmchip2";
  EXPECT_THAT([&] { const SysfsPwm pwm(other, PwmAccess::kProgram); },
              ::testing::ThrowsMessage<PwmError>(HasSubstr("dtoverlay=pwm")));
  other = spec();
  other.channel = 2;
  EXPECT_THAT([&] { const SysfsPwm pwm(other, PwmAccess::kProgram); },
              ::testing::ThrowsMessage<PwmError>(HasSubstr("has 2 channel(s)")));
  other = spec();
  other.duty_ns = kPeriod;
  EXPECT_THROW(SysfsPwm(other, PwmAccess::kProgram), std::invalid_argument);
}

TEST_F(PwmClass, ATriggerOnTheLoopedBackEdgesStopsTheStrobeWhenItGoes) {
  make_channel();
  ManualClock clock(1'000'000'000);
  auto input = std::make_unique<FakeGpioEdgeInput>(clock, GpioEdge::kRising);
  input->schedule_edges(1'000'000'000 + kPeriod, kPeriod, 3, true);
  auto pwm = std::make_unique<SysfsPwm>(spec(), PwmAccess::kProgram);
  const MonoNs period = pwm->period_ns();
  {
    PwmTrigger trigger(std::move(pwm),
                       std::make_unique<GpioInTrigger>(
                           std::move(input),
                           GpioInTriggerConfig{.expected_period_ns = period, .fsync_wired = true}));
    EXPECT_EQ(trigger.mode(), TriggerMode::kPwm);
    EXPECT_TRUE(trigger.hardware_synchronous());
    EXPECT_EQ(to_string(trigger.mode()), "pwm");
    Tick tick;
    clock.advance(kPeriod);
    ASSERT_EQ(trigger.wait(tick, 0), WaitResult::kTick);
    EXPECT_EQ(tick.t_ns, 1'000'000'000 + kPeriod) << "the kernel's stamp of the edge";
    EXPECT_EQ(slurp(channel() / "enable"), "1");
  }
  EXPECT_EQ(slurp(channel() / "enable"), "0");
}

}  // namespace
}  // namespace omega
