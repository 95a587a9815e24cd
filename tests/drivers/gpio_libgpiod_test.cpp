// The libgpiod backend against the real kernel interface of this machine, and
// the wording of every line error.
//
// The missing-chip tests open chips that exist nowhere ("gpiochip-omega-test")
// so they hold on a board with GPIO too; which fix the message offers depends
// on whether the machine has any /dev/gpiochip*, and the test checks the one
// that applies here.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "clock/clock.hpp"
#include "gpio/gpio_errors.hpp"
#include "gpio/gpio_line.hpp"
#include "gpio/trigger_factory.hpp"

namespace omega {
namespace {

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

bool machine_has_gpiochip() {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec)) {
    if (entry.path().filename().string().rfind("gpiochip", 0) == 0) return true;
  }
  return false;
}

template <typename Open>
GpioLineError expect_line_error(Open open) {
  try {
    open();
  } catch (const GpioLineError& e) {
    return e;
  }
  ADD_FAILURE() << "no GpioLineError thrown";
  return GpioLineError(GpioErrorKind::kRequestFailed, {}, "", "");
}

const GpioLineSpec kMissing{.chip = "gpiochip-omega-test", .line = "17", .consumer = "omegad-test"};

// The backend configure picked is the one for the libgpiod it found (1.x on
// Debian 12, 2.x on Debian 13), and it says which in the start-up log.
TEST(LibgpiodBackend, NamesTheVersionItWasBuiltFor) {
  EXPECT_EQ(std::string(gpio_backend_name()), "libgpiod " OMEGA_EXPECTED_GPIOD_VERSION);
}

TEST(LibgpiodBackend, AMissingChipIsAClearErrorForOutputs) {
  const GpioLineError e = expect_line_error([] { open_gpio_output(kMissing); });
  const std::string m = e.what();
  EXPECT_EQ(e.kind(), GpioErrorKind::kNoChip);
  EXPECT_EQ(e.spec().chip, "gpiochip-omega-test");
  EXPECT_TRUE(contains(m, "GPIO chip 'gpiochip-omega-test' not found")) << m;
  EXPECT_TRUE(contains(m, "line 17 on gpiochip-omega-test")) << m;
  EXPECT_TRUE(contains(m, "No such file or directory")) << m;
  if (machine_has_gpiochip()) {
    EXPECT_TRUE(contains(m, "gpiodetect")) << m;
    EXPECT_TRUE(contains(m, "[trigger] chip=")) << m;
  } else {
    EXPECT_TRUE(contains(m, "this machine has no /dev/gpiochip* device at all")) << m;
    EXPECT_TRUE(contains(m, "[trigger] mode = \"timer\"")) << m;
  }
}

TEST(LibgpiodBackend, AMissingChipIsAClearErrorForEdgeInputs) {
  const GpioLineError e =
      expect_line_error([] { open_gpio_edge_input(kMissing, GpioEdge::kRising); });
  EXPECT_EQ(e.kind(), GpioErrorKind::kNoChip);
  EXPECT_TRUE(contains(e.what(), "line 17 on gpiochip-omega-test")) << e.what();
}

TEST(LibgpiodBackend, TheDefaultChipOfAMachineWithoutGpioIsReportedMissing) {
  if (machine_has_gpiochip()) {
    // On a board /dev/gpiochip0 exists; the generic missing-chip tests above cover it.
    const GpioLineError e = expect_line_error(
        [] { open_gpio_output({.chip = "/dev/gpiochip-omega-test", .line = "GPIO17"}); });
    EXPECT_EQ(e.kind(), GpioErrorKind::kNoChip);
    return;
  }
  const GpioLineError e =
      expect_line_error([] { open_gpio_output({.chip = "gpiochip0", .line = "GPIO17"}); });
  const std::string m = e.what();
  EXPECT_EQ(e.kind(), GpioErrorKind::kNoChip);
  EXPECT_TRUE(contains(m, "GPIO chip 'gpiochip0' not found")) << m;
  EXPECT_TRUE(contains(m, "line 'GPIO17' on gpiochip0")) << m;
}

TEST(LibgpiodBackend, ADeviceThatIsNotAGpioChipIsSaidSo) {
  const GpioLineError e =
      expect_line_error([] { open_gpio_output({.chip = "/dev/null", .line = "3"}); });
  const std::string m = e.what();
  EXPECT_EQ(e.kind(), GpioErrorKind::kNotAChip);
  EXPECT_TRUE(contains(m, "'/dev/null' is not a GPIO chip")) << m;
  EXPECT_TRUE(contains(m, "[trigger] chip=")) << m;
}

TEST(LibgpiodBackend, TheFactoryOpensTheConfiguredLineAndChecksTimingFirst) {
  MonotonicClock clock;
  TriggerSpec spec{.mode = TriggerMode::kGpioOut,
                   .period_ns = 2'500'000,
                   .pulse_width_ns = 1'000'000,
                   .line = kMissing,
                   .pwm = {}};
  const GpioLineError e = expect_line_error([&] { make_trigger(spec, clock); });
  EXPECT_EQ(e.kind(), GpioErrorKind::kNoChip);
  // A bad width is reported as such even though the chip is missing too.
  spec.pulse_width_ns = 3'000'000;
  EXPECT_THROW(make_trigger(spec, clock), std::invalid_argument);
  spec.mode = TriggerMode::kGpioIn;
  EXPECT_EQ(expect_line_error([&] { make_trigger(spec, clock); }).kind(), GpioErrorKind::kNoChip);
  spec.mode = TriggerMode::kTimer;
  const auto timer = make_trigger(spec, clock);
  ASSERT_NE(timer, nullptr);
  EXPECT_EQ(timer->mode(), TriggerMode::kTimer);
  EXPECT_FALSE(timer->hardware_synchronous());
}

// The kernel conditions below (a busy line, a line past the chip's end) need
// real GPIO; the backend reaches them through these builders, tested here.

TEST(GpioErrorWording, ABusyLineNamesChipLineConsumerAndFix) {
  const GpioLineError e = gpio_busy_error({.chip = "gpiochip0", .line = "17"}, "foo");
  EXPECT_EQ(e.kind(), GpioErrorKind::kBusy);
  EXPECT_EQ(e.holder(), "foo");
  EXPECT_STREQ(e.what(),
               "line 17 on gpiochip0 is in use by 'foo': stop it or choose another line in "
               "[trigger] line=");
}

TEST(GpioErrorWording, ABusyLineWithoutAConsumerNameSaysWhoUsuallyHoldsIt) {
  const std::string m = gpio_busy_error({.chip = "gpiochip0", .line = "GPIO4"}, "").what();
  EXPECT_TRUE(contains(m, "line 'GPIO4' on gpiochip0 is in use by an unnamed consumer")) << m;
  EXPECT_TRUE(contains(m, "/sys/class/gpio")) << m;
  EXPECT_TRUE(contains(m, "[trigger] line=")) << m;
}

TEST(GpioErrorWording, AMissingLineGivesTheChipsRange) {
  const std::string by_offset =
      gpio_no_line_error({.chip = "gpiochip0", .line = "60"}, "pinctrl-bcm2711", 58).what();
  EXPECT_EQ(by_offset,
            "line 60 does not exist on gpiochip0 ('pinctrl-bcm2711', 58 lines, offsets 0..57): "
            "choose another line in [trigger] line= (gpioinfo gpiochip0 lists them)");
  const std::string by_name =
      gpio_no_line_error({.chip = "gpiochip0", .line = "GPIO99"}, "pinctrl-bcm2711", 58).what();
  EXPECT_TRUE(contains(by_name, "no line named 'GPIO99' on gpiochip0")) << by_name;
}

TEST(GpioErrorWording, PermissionAndOtherRefusals) {
  const std::string denied =
      gpio_permission_error({.chip = "gpiochip0", .line = "17"}, "opening the chip").what();
  EXPECT_TRUE(contains(denied, "permission denied opening the chip for line 17 on gpiochip0"))
      << denied;
  EXPECT_TRUE(contains(denied, "group 'gpio'")) << denied;
  const std::string refused =
      gpio_request_error({.chip = "gpiochip0", .line = "17", .consumer = "omegad"}, "output",
                         "Invalid argument")
          .what();
  EXPECT_TRUE(contains(refused,
                       "requesting line 17 on gpiochip0 as output for 'omegad' failed "
                       "(Invalid argument)"))
      << refused;
}

}  // namespace
}  // namespace omega
