// The libgpiod 2.x backend of gpio_line.hpp (Debian 13, Raspberry Pi OS
// trixie): the only source built against the 2.x API, chosen at configure
// time in place of gpiod_v1_lines.cpp. Both give one behaviour: the same
// chip names, the same errors (gpio_errors.hpp), the same timestamps.
//
// libgpiod 2.x speaks the kernel's v2 GPIO character-device ABI (Linux 5.10
// and later). Facts it relies on:
//  - A chip is opened by path only; names ("gpiochip0"), numbers ("0") and
//    labels ("pinctrl-bcm2711"), which 1.x looked up itself, are resolved here.
//  - A line held by another consumer makes the request fail with EBUSY; the
//    holder's label is then in the chip's line info (line_info::consumer()).
//  - Edge events are stamped in the hard-IRQ handler on the clock the request
//    names; it is set to CLOCK_MONOTONIC explicitly, the clock every tick
//    of omegad is on.
//  - The request outlives the chip handle: each request has a descriptor of
//    its own, so the chip is closed once the line is requested.
#include <sys/stat.h>

#include <cerrno>
#include <filesystem>
#include <gpiod.hpp>
#include <optional>
#include <system_error>

#include "gpio/gpio_backend_support.hpp"
#include "gpio/gpio_errors.hpp"
#include "gpio/gpio_line.hpp"

#ifndef OMEGA_GPIOD_VERSION
#error "OMEGA_GPIOD_VERSION (the libgpiod version found) comes from drivers/gpio/CMakeLists.txt"
#endif

namespace omega {
namespace {

bool is_character_device(const std::filesystem::path& path) {
  struct stat st {};
  return stat(path.c_str(), &st) == 0 && S_ISCHR(st.st_mode);
}

// The chip whose label is `label`, among the GPIO chips of /dev.
std::optional<std::filesystem::path> chip_with_label(const std::string& label) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec)) {
    if (entry.path().filename().string().rfind("gpiochip", 0) != 0) continue;
    try {
      if (gpiod::chip(entry.path()).get_info().label() == label) return entry.path();
    } catch (const std::exception&) {
      // A chip we may not open is not the one asked for by label; a real
      // permission problem shows when the chip is named by path.
    }
  }
  return std::nullopt;
}

// As libgpiod 1.x's OPEN_LOOKUP: a path, a number, a name in /dev, or a label.
std::filesystem::path chip_path(const std::string& chip) {
  if (!chip.empty() && chip.front() == '/') return chip;
  if (is_line_offset(chip)) return "/dev/gpiochip" + chip;
  const std::filesystem::path in_dev = std::filesystem::path("/dev") / chip;
  if (is_character_device(in_dev)) return in_dev;
  return chip_with_label(chip).value_or(in_dev);
}

gpiod::chip open_chip(const GpioLineSpec& spec) {
  try {
    return gpiod::chip(chip_path(spec.chip));
  } catch (const std::system_error& e) {
    throw chip_open_error(spec, e.code().value());
  }
}

unsigned find_offset(const gpiod::chip& chip, const GpioLineSpec& spec) {
  const gpiod::chip_info info = chip.get_info();
  const auto num_lines = static_cast<unsigned>(info.num_lines());
  if (is_line_offset(spec.line)) {
    // More digits than any chip has lines: not worth parsing (and stoul would throw).
    const unsigned long offset = spec.line.size() > 6 ? ~0ul : std::stoul(spec.line);
    if (offset >= num_lines) throw gpio_no_line_error(spec, info.label(), num_lines);
    return static_cast<unsigned>(offset);
  }
  int offset = -1;
  try {
    offset = chip.get_line_offset_from_name(spec.line);
  } catch (const std::system_error&) {
    offset = -1;
  }
  if (offset < 0) throw gpio_no_line_error(spec, info.label(), num_lines);
  return static_cast<unsigned>(offset);
}

gpiod::line_request request_line(gpiod::chip& chip, unsigned offset,
                                 const gpiod::line_settings& settings, const GpioLineSpec& spec,
                                 std::string_view direction) {
  try {
    return chip.prepare_request()
        .set_consumer(spec.consumer)
        .add_line_settings(offset, settings)
        .do_request();
  } catch (const std::system_error& e) {
    throw line_request_error(spec, e.code().value(), direction, [&chip, offset]() -> std::string {
      try {
        return chip.get_line_info(offset).consumer();
      } catch (const std::system_error&) {
        return "";
      }
    });
  }
}

gpiod::line::value level(bool high) {
  return high ? gpiod::line::value::ACTIVE : gpiod::line::value::INACTIVE;
}

gpiod::line::edge to_gpiod(GpioEdge edge) {
  switch (edge) {
    case GpioEdge::kRising: return gpiod::line::edge::RISING;
    case GpioEdge::kFalling: return gpiod::line::edge::FALLING;
    case GpioEdge::kBoth: return gpiod::line::edge::BOTH;
  }
  return gpiod::line::edge::RISING;
}

gpiod::line::bias to_gpiod(GpioBias bias) {
  switch (bias) {
    case GpioBias::kAsIs: return gpiod::line::bias::AS_IS;
    case GpioBias::kDisabled: return gpiod::line::bias::DISABLED;
    case GpioBias::kPullUp: return gpiod::line::bias::PULL_UP;
    case GpioBias::kPullDown: return gpiod::line::bias::PULL_DOWN;
  }
  return gpiod::line::bias::AS_IS;
}

class GpiodOutputLine final : public GpioOutputLine {
 public:
  GpiodOutputLine(const GpioLineSpec& spec, bool initial_high)
      : GpiodOutputLine(spec, initial_high, open_chip(spec)) {}
  ~GpiodOutputLine() override {
    try {
      request_.set_value(offset_, level(false));  // leave the strobe idle for whoever is next
      request_.release();
    } catch (const std::exception&) {
    }
  }
  GpiodOutputLine(const GpiodOutputLine&) = delete;
  GpiodOutputLine& operator=(const GpiodOutputLine&) = delete;

  bool set(bool high) noexcept override {
    try {
      request_.set_value(offset_, level(high));
      return true;
    } catch (const std::exception&) {
      return false;
    }
  }
  [[nodiscard]] std::string describe() const override { return description_; }

 private:
  GpiodOutputLine(const GpioLineSpec& spec, bool initial_high, gpiod::chip chip)
      : offset_(find_offset(chip, spec)),
        request_(request_line(chip, offset_,
                              gpiod::line_settings()
                                  .set_direction(gpiod::line::direction::OUTPUT)
                                  .set_output_value(level(initial_high)),
                              spec, "output")),
        description_(describe_requested_line(spec, offset_)) {}

  unsigned offset_;
  gpiod::line_request request_;
  std::string description_;
};

class GpiodEdgeInput final : public GpioEdgeInput {
 public:
  GpiodEdgeInput(const GpioLineSpec& spec, GpioEdge edge, GpioBias bias)
      : GpiodEdgeInput(spec, edge, bias, open_chip(spec)) {}
  ~GpiodEdgeInput() override {
    try {
      request_.release();
    } catch (const std::exception&) {
    }
  }
  GpiodEdgeInput(const GpiodEdgeInput&) = delete;
  GpiodEdgeInput& operator=(const GpiodEdgeInput&) = delete;

  GpioWaitResult wait(GpioEdgeEvent& out, MonoNs timeout_ns) noexcept override {
    int event_fd = -1;
    try {
      event_fd = request_.fd();
    } catch (const std::exception&) {
      return GpioWaitResult::kError;
    }
    const GpioWaitResult ready = waiter_.wait_readable(event_fd, timeout_ns);
    if (ready != GpioWaitResult::kEdge) return ready;
    try {
      // One event at a time: the rest stay queued in the kernel, oldest first.
      if (request_.read_edge_events(events_, 1) == 0) return GpioWaitResult::kError;
      const gpiod::edge_event& event = events_.get_event(0);
      out.t_ns = static_cast<MonoNs>(event.timestamp_ns().ns());
      out.rising = event.type() == gpiod::edge_event::event_type::RISING_EDGE;
      return GpioWaitResult::kEdge;
    } catch (const std::exception&) {
      return GpioWaitResult::kError;
    }
  }

  void interrupt() noexcept override { waiter_.interrupt(); }

  [[nodiscard]] std::string describe() const override { return description_; }

 private:
  GpiodEdgeInput(const GpioLineSpec& spec, GpioEdge edge, GpioBias bias, gpiod::chip chip)
      : offset_(find_offset(chip, spec)),
        request_(request_line(chip, offset_,
                              gpiod::line_settings()
                                  .set_direction(gpiod::line::direction::INPUT)
                                  .set_edge_detection(to_gpiod(edge))
                                  .set_bias(to_gpiod(bias))
                                  .set_event_clock(gpiod::line::clock::MONOTONIC),
                              spec, "edge input")),
        description_(describe_requested_line(spec, offset_)),
        waiter_(description_) {}

  unsigned offset_;
  gpiod::line_request request_;
  std::string description_;
  EdgeWaiter waiter_;
  gpiod::edge_event_buffer events_{1};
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
