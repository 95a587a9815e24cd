// What both libgpiod backends (gpiod_v1_lines.cpp, gpiod_v2_lines.cpp) share
// and what does not depend on libgpiod's API: how a line is named, whether the
// machine has GPIO at all, and the interruptible wait on an event descriptor.
#pragma once

#include <functional>
#include <string>
#include <string_view>

#include "gpio/gpio_errors.hpp"
#include "gpio/gpio_line.hpp"
#include "posix/unique_fd.hpp"

namespace omega {

/// True for a line given by offset ("17"), false for one given by name ("GPIO17").
bool is_line_offset(std::string_view line) noexcept;
/// strerror's wording of an errno value.
std::string errno_text(int err);
/// Whether this machine has any /dev/gpiochip* at all (the fix a missing chip
/// calls for depends on it).
bool any_gpiochip_present();
/// "line 17 on gpiochip0" or "line 17 ('GPIO17') on gpiochip0" once the
/// offset of a named line is known.
std::string describe_requested_line(const GpioLineSpec& spec, unsigned offset);

/// The error for a chip libgpiod could not open, from its errno.
GpioLineError chip_open_error(const GpioLineSpec& spec, int err);
/// The error for a line request the kernel refused, from its errno; for EBUSY
/// `holder` is asked which consumer holds the line ("" when it cannot say).
GpioLineError line_request_error(const GpioLineSpec& spec, int err, std::string_view direction,
                                 const std::function<std::string()>& holder);

/// Waits for a line's event descriptor to become readable, and lets another
/// thread cut every wait short (GpioEdgeInput::interrupt()) through an eventfd
/// whose counter, once written, stays non-zero.
class EdgeWaiter {
 public:
  /// `what` names the line in the error thrown when no eventfd can be made.
  explicit EdgeWaiter(const std::string& what);
  EdgeWaiter(const EdgeWaiter&) = delete;
  EdgeWaiter& operator=(const EdgeWaiter&) = delete;

  /// kEdge: `event_fd` is readable. Waits at most timeout_ns (0 only polls);
  /// a signal does not shorten the wait.
  GpioWaitResult wait_readable(int event_fd, MonoNs timeout_ns) const noexcept;
  void interrupt() noexcept;

 private:
  UniqueFd wake_fd_;
};

}  // namespace omega
