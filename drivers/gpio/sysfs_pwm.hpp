// A hardware PWM channel through the kernel's sysfs PWM class
// (Documentation/ABI/testing/sysfs-class-pwm): <root>/<chip>/export, npwm,
// and per channel pwmN/period, duty_cycle, polarity and enable, times in
// nanoseconds. On a Raspberry Pi the channel comes from a device-tree
// overlay (dtoverlay=pwm,pin=18,func=2: PWM0 on GPIO18, docs/install.md).
// The counter runs from the PWM clock, so its edges keep their period to the
// crystal's accuracy whatever the scheduler does: a strobe free of jitter.
//
// Programming needs /sys writable, which the packaged unit's sandbox is not
// (ProtectKernelTunables=): there `omegad --start-pwm` programs the channel
// before the daemon starts, as root, and the daemon only checks that it runs
// as configured (PwmAccess::kCheck).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "omega/types.hpp"

namespace omega {

struct PwmSpec {
  std::string root = "/sys/class/pwm";  ///< the class directory (tests give one of their own)
  std::string chip = "pwmchip0";
  unsigned channel = 0;
  MonoNs period_ns = 0;
  MonoNs duty_ns = 0;  ///< high time of each period
  /// How long to wait for the channel's files after an export (udev gives
  /// them their group and mode a moment after the kernel makes them).
  MonoNs export_wait_ns = 2'000'000'000;
};

enum class PwmAccess : std::uint8_t {
  kProgram,  ///< export, program and enable the channel; disable it when done
  kStart,    ///< the same, and leave it running (omegad --start-pwm)
  kCheck,    ///< touch nothing: the channel must already run as specified
};

/// Names the file that refused what, and the fix.
class PwmError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class SysfsPwm {
 public:
  /// Throws std::invalid_argument for a period or high time that cannot
  /// work, PwmError when the kernel refuses or (kCheck) the channel does not
  /// run as specified.
  SysfsPwm(const PwmSpec& spec, PwmAccess access);
  /// kProgram: disables the channel, and unexports it if it exported it.
  ~SysfsPwm();
  SysfsPwm(const SysfsPwm&) = delete;
  SysfsPwm& operator=(const SysfsPwm&) = delete;

  /// The period the channel runs at, read back: the hardware rounds to its
  /// clock's ticks.
  [[nodiscard]] MonoNs period_ns() const noexcept { return period_ns_; }
  [[nodiscard]] MonoNs duty_ns() const noexcept { return duty_ns_; }
  [[nodiscard]] const std::string& channel_path() const noexcept { return channel_path_; }

 private:
  void program();
  void check() const;

  PwmSpec spec_;
  PwmAccess access_;
  std::string chip_path_;
  std::string channel_path_;
  bool exported_ = false;
  MonoNs period_ns_ = 0;
  MonoNs duty_ns_ = 0;
};

/// omegad --stop-pwm: disables the channel (and unexports it). Throws PwmError.
void stop_pwm(const PwmSpec& spec);

}  // namespace omega
