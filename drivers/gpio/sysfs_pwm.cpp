#include "gpio/sysfs_pwm.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string_view>
#include <thread>

namespace omega {
namespace {

constexpr std::string_view kOverlayHint =
    "on a Raspberry Pi add dtoverlay=pwm,pin=18,func=2 to /boot/firmware/config.txt and reboot "
    "(docs/install.md), or set trigger.pwm_chip to one that /sys/class/pwm lists";

/// The hardware rounds a period to its clock's ticks: a channel whose period
/// is within this of the one asked for runs as asked.
constexpr double kPeriodTolerance = 1e-3;

bool path_exists(const std::string& path) {
  return ::access(path.c_str(), F_OK) == 0;
}

/// One sysfs attribute, written whole.
void write_attribute(const std::string& file, const std::string& value) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0) {
    const int error = errno;
    throw PwmError("cannot open " + file + " to write: " + std::strerror(error) +
                   (error == EACCES || error == EROFS
                        ? "; run omegad --start-pwm as root (the packaged unit does)"
                        : ""));
  }
  const ssize_t n = ::write(fd, value.data(), value.size());
  const int error = errno;
  ::close(fd);
  if (n != static_cast<ssize_t>(value.size())) {
    throw PwmError(
        "writing \"" + value + "\" to " + file +
        " failed: " + (n < 0 ? std::strerror(error) : "short write") +
        (n < 0 && error == EINVAL ? " (the hardware cannot run that period or high time)" : ""));
  }
}

std::string read_attribute(const std::string& file) {
  std::ifstream in(file);
  std::string text;
  std::getline(in, text);
  return text;
}

MonoNs read_ns_attribute(const std::string& file) {
  const std::string text = read_attribute(file);
  MonoNs value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || text.empty()) {
    throw PwmError(file + " reads \"" + text + "\", not a time in ns");
  }
  return value;
}

}  // namespace

SysfsPwm::SysfsPwm(const PwmSpec& spec, PwmAccess access)
    : spec_(spec),
      access_(access),
      chip_path_(spec.root + "/" + spec.chip),
      channel_path_(chip_path_ + "/pwm" + std::to_string(spec.channel)) {
  if (spec.period_ns <= 0 || spec.duty_ns <= 0 || spec.duty_ns >= spec.period_ns) {
    throw std::invalid_argument("a PWM strobe needs a period > 0 and a high time inside it");
  }
  if (!path_exists(chip_path_)) {
    throw PwmError("no PWM chip " + chip_path_ + ": " + std::string(kOverlayHint));
  }
  const std::string npwm = read_attribute(chip_path_ + "/npwm");
  unsigned channels = 0;
  const auto [end, error] = std::from_chars(npwm.data(), npwm.data() + npwm.size(), channels);
  if (error == std::errc() && end == npwm.data() + npwm.size() && channels <= spec.channel) {
    throw PwmError(chip_path_ + " has " + npwm + " channel(s); trigger.pwm_channel = " +
                   std::to_string(spec.channel) + " is not one of them");
  }
  if (access == PwmAccess::kCheck) {
    check();
  } else {
    program();
  }
  period_ns_ = read_ns_attribute(channel_path_ + "/period");
  duty_ns_ = read_ns_attribute(channel_path_ + "/duty_cycle");
}

void SysfsPwm::program() {
  if (!path_exists(channel_path_)) {
    write_attribute(chip_path_ + "/export", std::to_string(spec_.channel));
    exported_ = true;
    // The kernel makes the channel's directory at once; udev makes its
    // files writable for the service's group a moment later.
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::nanoseconds(spec_.export_wait_ns);
    while (::access((channel_path_ + "/enable").c_str(), W_OK) != 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        throw PwmError(channel_path_ + "/enable is not there or not writable after the export (" +
                       std::strerror(errno) + "); run omegad --start-pwm as root");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  // A channel left running (by hand, or by an omegad that was killed) is
  // stopped first: polarity changes only while it is off, and the new
  // period must not meet a longer old high time (the kernel refuses that).
  write_attribute(channel_path_ + "/enable", "0");
  write_attribute(channel_path_ + "/duty_cycle", "0");
  write_attribute(channel_path_ + "/period", std::to_string(spec_.period_ns));
  write_attribute(channel_path_ + "/duty_cycle", std::to_string(spec_.duty_ns));
  if (path_exists(channel_path_ + "/polarity"))
    write_attribute(channel_path_ + "/polarity", "normal");
  write_attribute(channel_path_ + "/enable", "1");
}

void SysfsPwm::check() const {
  const auto wanted = static_cast<double>(spec_.period_ns);
  const bool running =
      path_exists(channel_path_) && read_attribute(channel_path_ + "/enable") == "1";
  const MonoNs period = running ? read_ns_attribute(channel_path_ + "/period") : 0;
  const MonoNs duty = running ? read_ns_attribute(channel_path_ + "/duty_cycle") : 0;
  const bool as_asked =
      std::abs(static_cast<double>(period) - wanted) <= kPeriodTolerance * wanted && duty > 0 &&
      duty < period &&
      (!path_exists(channel_path_ + "/polarity") ||
       read_attribute(channel_path_ + "/polarity") == "normal");
  if (as_asked) return;
  throw PwmError(
      channel_path_ +
      (running ? " runs with period " + std::to_string(period) + " ns, high " +
                     std::to_string(duty) + " ns"
               : " is not running") +
      ", not with period " + std::to_string(spec_.period_ns) +
      " ns as this configuration needs: the service's sandbox keeps /sys read-only, so "
      "`omegad --config FILE --start-pwm` must program it first, as root (the packaged unit "
      "runs it before omegad starts; started by hand, run it yourself)");
}

SysfsPwm::~SysfsPwm() {
  if (access_ != PwmAccess::kProgram) return;
  try {
    write_attribute(channel_path_ + "/enable", "0");
    if (exported_) write_attribute(chip_path_ + "/unexport", std::to_string(spec_.channel));
  } catch (const PwmError&) {  // NOLINT(bugprone-empty-catch): nothing is left to tell
  }
}

void stop_pwm(const PwmSpec& spec) {
  const std::string chip = spec.root + "/" + spec.chip;
  const std::string channel = chip + "/pwm" + std::to_string(spec.channel);
  if (!path_exists(channel)) return;  // not exported: nothing runs
  write_attribute(channel + "/enable", "0");
  write_attribute(chip + "/unexport", std::to_string(spec.channel));
}

}  // namespace omega
