// The service manager's side channel (sd_notify(3)): READY, STATUS, WATCHDOG,
// RELOADING and STOPPING. Without NOTIFY_SOCKET every call does nothing, so
// the daemon runs the same under systemd, in a terminal and in tests.
#pragma once

#include <string_view>

#include "omega/types.hpp"

namespace omega::service {

class Notifier {
 public:
  /// Reads NOTIFY_SOCKET and WATCHDOG_USEC (and WATCHDOG_PID) once.
  Notifier();

  [[nodiscard]] bool enabled() const noexcept { return enabled_; }
  /// The watchdog timeout systemd set (WatchdogSec=), 0 when there is none.
  [[nodiscard]] MonoNs watchdog_timeout_ns() const noexcept { return watchdog_ns_; }

  void ready(std::string_view status) const;
  void status(std::string_view status) const;
  void watchdog() const;
  void reloading() const;
  void stopping() const;

 private:
  void send(std::string_view message) const;

  bool enabled_ = false;
  MonoNs watchdog_ns_ = 0;
};

}  // namespace omega::service
