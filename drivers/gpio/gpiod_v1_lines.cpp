// The libgpiod 1.x backend of gpio_line.hpp: the only source that includes gpiod.hpp.
//
// libgpiod 1.x speaks the kernel's v1 GPIO character-device ABI. Facts it relies on:
//  - A line held by another consumer makes the request fail with EBUSY; the
//    holder's label is then in the line info (gpiod::line::consumer()).
//  - Edge events carry the kernel's timestamp, taken in the hard-IRQ handler.
//    Since Linux 5.7 (commit 26d060e47e25) the v1 ABI stamps with
//    CLOCK_MONOTONIC; before that with CLOCK_REALTIME. Debian 12 and Raspberry
//    Pi OS bookworm ship 6.x kernels, so the stamp is monotonic there; older
//    kernels are detected per event and converted (see to_monotonic()).
//  - The v1 event queue holds 16 events and silently drops new ones when full,
//    and v1 events have no sequence number: lost edges can only be inferred
//    from timing (GpioInTrigger does that).
#include <algorithm>
#include <cerrno>
#include <ctime>
#include <gpiod.hpp>
#include <system_error>

#include "gpio/gpio_backend_support.hpp"
#include "gpio/gpio_errors.hpp"
#include "gpio/gpio_line.hpp"

#ifndef OMEGA_GPIOD_VERSION
#error "OMEGA_GPIOD_VERSION (the libgpiod version found) comes from drivers/gpio/CMakeLists.txt"
#endif

namespace omega {
namespace {

MonoNs clock_ns(clockid_t id) noexcept {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<MonoNs>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

gpiod::chip open_chip(const GpioLineSpec& spec) {
  try {
    return gpiod::chip(spec.chip, gpiod::chip::OPEN_LOOKUP);
  } catch (const std::system_error& e) {
    throw chip_open_error(spec, e.code().value());
  }
}

gpiod::line find_line(const gpiod::chip& chip, const GpioLineSpec& spec) {
  gpiod::line line;
  if (is_line_offset(spec.line)) {
    // More digits than any chip has lines: not worth parsing (and stoul would throw).
    const unsigned long offset = spec.line.size() > 6 ? ~0ul : std::stoul(spec.line);
    if (offset >= chip.num_lines()) throw gpio_no_line_error(spec, chip.label(), chip.num_lines());
    line = chip.get_line(static_cast<unsigned>(offset));
  } else {
    try {
      line = chip.find_line(spec.line);
    } catch (const std::system_error&) {
      line = gpiod::line();
    }
    if (!line) throw gpio_no_line_error(spec, chip.label(), chip.num_lines());
  }
  return line;
}

void request_line(gpiod::line& line, const gpiod::line_request& request, int default_value,
                  const GpioLineSpec& spec, std::string_view direction) {
  try {
    line.request(request, default_value);
  } catch (const std::system_error& e) {
    throw line_request_error(spec, e.code().value(), direction, [&line]() -> std::string {
      try {
        line.update();  // the info read at lookup may predate the other consumer
        return line.consumer();
      } catch (const std::system_error&) {
        return "";
      }
    });
  }
}

class GpiodOutputLine final : public GpioOutputLine {
 public:
  GpiodOutputLine(const GpioLineSpec& spec, bool initial_high)
      : chip_(open_chip(spec)), line_(find_line(chip_, spec)) {
    gpiod::line_request request;
    request.consumer = spec.consumer;
    request.request_type = gpiod::line_request::DIRECTION_OUTPUT;
    request_line(line_, request, initial_high ? 1 : 0, spec, "output");
    description_ = describe_requested_line(spec, line_.offset());
  }
  ~GpiodOutputLine() override {
    try {
      line_.set_value(0);  // leave the strobe idle for whoever takes the line next
      line_.release();
    } catch (const std::system_error&) {
    }
  }
  GpiodOutputLine(const GpiodOutputLine&) = delete;
  GpiodOutputLine& operator=(const GpiodOutputLine&) = delete;

  bool set(bool high) noexcept override {
    try {
      line_.set_value(high ? 1 : 0);
      return true;
    } catch (const std::system_error&) {
      return false;
    }
  }
  [[nodiscard]] std::string describe() const override { return description_; }

 private:
  gpiod::chip chip_;
  gpiod::line line_;
  std::string description_;
};

class GpiodEdgeInput final : public GpioEdgeInput {
 public:
  GpiodEdgeInput(const GpioLineSpec& spec, GpioEdge edge, GpioBias bias)
      : chip_(open_chip(spec)),
        line_(find_line(chip_, spec)),
        description_(describe_requested_line(spec, line_.offset())),
        waiter_(description_) {
    gpiod::line_request request;
    request.consumer = spec.consumer;
    switch (edge) {
      case GpioEdge::kRising: request.request_type = gpiod::line_request::EVENT_RISING_EDGE; break;
      case GpioEdge::kFalling:
        request.request_type = gpiod::line_request::EVENT_FALLING_EDGE;
        break;
      case GpioEdge::kBoth: request.request_type = gpiod::line_request::EVENT_BOTH_EDGES; break;
    }
    switch (bias) {
      case GpioBias::kAsIs: break;
      case GpioBias::kDisabled: request.flags = gpiod::line_request::FLAG_BIAS_DISABLE; break;
      case GpioBias::kPullUp: request.flags = gpiod::line_request::FLAG_BIAS_PULL_UP; break;
      case GpioBias::kPullDown: request.flags = gpiod::line_request::FLAG_BIAS_PULL_DOWN; break;
    }
    request_line(line_, request, 0, spec, "edge input");
  }
  ~GpiodEdgeInput() override {
    try {
      line_.release();
    } catch (const std::system_error&) {
    }
  }
  GpiodEdgeInput(const GpiodEdgeInput&) = delete;
  GpiodEdgeInput& operator=(const GpiodEdgeInput&) = delete;

  GpioWaitResult wait(GpioEdgeEvent& out, MonoNs timeout_ns) noexcept override {
    int event_fd = -1;
    try {
      event_fd = line_.event_get_fd();
    } catch (const std::system_error&) {
      return GpioWaitResult::kError;
    }
    const GpioWaitResult ready = waiter_.wait_readable(event_fd, timeout_ns);
    if (ready != GpioWaitResult::kEdge) return ready;
    try {
      const gpiod::line_event event = line_.event_read();
      out.t_ns = to_monotonic(static_cast<MonoNs>(event.timestamp.count()));
      out.rising = event.event_type == gpiod::line_event::RISING_EDGE;
      return GpioWaitResult::kEdge;
    } catch (const std::system_error&) {
      return GpioWaitResult::kError;
    }
  }

  void interrupt() noexcept override { waiter_.interrupt(); }

  [[nodiscard]] std::string describe() const override { return description_; }

 private:
  // Kernels before 5.7 stamp v1 events with CLOCK_REALTIME, which is decades
  // ahead of CLOCK_MONOTONIC; a stamp later than "now" on the monotonic clock
  // cannot be monotonic, and is shifted by the current realtime-monotonic offset.
  static MonoNs to_monotonic(MonoNs stamp) noexcept {
    const MonoNs mono_now = clock_ns(CLOCK_MONOTONIC);
    if (stamp <= mono_now + kNsPerSecond) return stamp;
    return stamp - (clock_ns(CLOCK_REALTIME) - mono_now);
  }

  gpiod::chip chip_;
  gpiod::line line_;
  std::string description_;
  EdgeWaiter waiter_;
};

}  // namespace

std::unique_ptr<GpioOutputLine> open_gpio_output(const GpioLineSpec& spec, bool initial_high) {
  return std::make_unique<GpiodOutputLine>(spec, initial_high);
}

std::unique_ptr<GpioEdgeInput> open_gpio_edge_input(const GpioLineSpec& spec, GpioEdge edge,
                                                    GpioBias bias) {
  return std::make_unique<GpiodEdgeInput>(spec, edge, bias);
}

std::string_view gpio_backend_name() noexcept {
  return "libgpiod " OMEGA_GPIOD_VERSION;
}

}  // namespace omega
