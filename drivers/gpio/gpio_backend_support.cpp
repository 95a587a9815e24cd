#include "gpio/gpio_backend_support.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <ctime>
#include <filesystem>
#include <system_error>

namespace omega {
namespace {

MonoNs monotonic_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<MonoNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

}  // namespace

bool is_line_offset(std::string_view line) noexcept {
  return !line.empty() && std::all_of(line.begin(), line.end(), [](char c) {
    return std::isdigit(static_cast<unsigned char>(c)) != 0;
  });
}

std::string errno_text(int err) {
  return std::error_code(err, std::generic_category()).message();
}

bool any_gpiochip_present() {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec)) {
    if (entry.path().filename().string().rfind("gpiochip", 0) == 0) return true;
  }
  return false;
}

std::string describe_requested_line(const GpioLineSpec& spec, unsigned offset) {
  std::string s = "line " + std::to_string(offset);
  if (!is_line_offset(spec.line)) s += " ('" + spec.line + "')";
  return s + " on " + spec.chip;
}

GpioLineError chip_open_error(const GpioLineSpec& spec, int err) {
  if (err == EACCES || err == EPERM) return gpio_permission_error(spec, "opening the chip");
  // libgpiod checks that the node is a GPIO character device: another gives ENOTTY or ENODEV.
  if (err == ENOTTY || err == ENODEV) return gpio_not_a_chip_error(spec, errno_text(err));
  return gpio_no_chip_error(spec, errno_text(err), any_gpiochip_present());
}

GpioLineError line_request_error(const GpioLineSpec& spec, int err, std::string_view direction,
                                 const std::function<std::string()>& holder) {
  if (err == EBUSY) return gpio_busy_error(spec, holder());
  if (err == EACCES || err == EPERM) return gpio_permission_error(spec, "requesting the line");
  return gpio_request_error(spec, direction, errno_text(err));
}

EdgeWaiter::EdgeWaiter(const std::string& what) {
  wake_fd_.reset(eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
  if (!wake_fd_) {
    throw std::system_error(errno, std::generic_category(),
                            "eventfd for waking the " + what + " wait");
  }
}

GpioWaitResult EdgeWaiter::wait_readable(int event_fd, MonoNs timeout_ns) const noexcept {
  pollfd fds[2] = {{event_fd, POLLIN | POLLPRI, 0}, {wake_fd_.get(), POLLIN, 0}};
  const MonoNs deadline = monotonic_now_ns() + std::max<MonoNs>(timeout_ns, 0);
  for (;;) {
    const MonoNs left = std::max<MonoNs>(0, deadline - monotonic_now_ns());
    timespec ts{static_cast<time_t>(left / kNsPerSecond), static_cast<long>(left % kNsPerSecond)};
    const int rc = ppoll(fds, 2, &ts, nullptr);
    if (rc < 0 && errno == EINTR) continue;  // the remaining time is recomputed from the deadline
    if (rc < 0) return GpioWaitResult::kError;
    if (rc == 0) return GpioWaitResult::kTimeout;
    break;
  }
  if (fds[1].revents != 0) return GpioWaitResult::kInterrupted;
  if ((fds[0].revents & (POLLERR | POLLHUP | POLLNVAL)) != 0) return GpioWaitResult::kError;
  return GpioWaitResult::kEdge;
}

void EdgeWaiter::interrupt() noexcept {
  const std::uint64_t one = 1;
  // The counter stays non-zero: every later poll sees the wake too.
  [[maybe_unused]] const ssize_t n = write(wake_fd_.get(), &one, sizeof one);
}

}  // namespace omega
