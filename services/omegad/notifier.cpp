#include "omegad/notifier.hpp"

#include <systemd/sd-daemon.h>

#include <cstdlib>
#include <ctime>
#include <string>

namespace omega::service {

Notifier::Notifier() {
  enabled_ = std::getenv("NOTIFY_SOCKET") != nullptr;
  std::uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0) watchdog_ns_ = static_cast<MonoNs>(usec) * 1000;
}

void Notifier::send(std::string_view message) const {
  if (!enabled_) return;
  const std::string text(message);
  sd_notify(0, text.c_str());
}

void Notifier::ready(std::string_view status) const {
  send("READY=1\nSTATUS=" + std::string(status));
}

void Notifier::status(std::string_view status) const {
  send("STATUS=" + std::string(status));
}

void Notifier::watchdog() const {
  send("WATCHDOG=1");
}

void Notifier::reloading() const {
  // MONOTONIC_USEC lets systemd (>= 253, Type=notify-reload) order the reload.
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  const auto usec = static_cast<long long>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
  send("RELOADING=1\nMONOTONIC_USEC=" + std::to_string(usec));
}

void Notifier::stopping() const {
  send("STOPPING=1");
}

}  // namespace omega::service
