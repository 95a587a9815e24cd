// The two GPIO line roles a trigger needs, kept free of any libgpiod type.
//
// Every libgpiod call lives behind these interfaces, in one backend source
// chosen at configure time (gpiod_v1_lines.cpp for libgpiod 1.6,
// gpiod_v2_lines.cpp for 2.x; drivers/gpio/CMakeLists.txt). The fakes
// (fake_gpio.hpp) implement the same interfaces for tests and the simulated rig.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "omega/names.hpp"
#include "omega/types.hpp"

namespace omega {

/// Which line, on which chip, requested under which consumer label.
struct GpioLineSpec {
  std::string chip = "gpiochip0";   ///< a name ("gpiochip0"), a path ("/dev/gpiochip0") or a number
  std::string line;                 ///< an offset ("17") or a line name ("GPIO17")
  std::string consumer = "omegad";  ///< the label gpioinfo shows while we hold the line
};

enum class GpioEdge : std::uint8_t { kRising, kFalling, kBoth };
/// One table, both directions (omega/names.hpp).
inline constexpr std::array<NamedValue<GpioEdge>, 3> kGpioEdgeNames{{
    {GpioEdge::kRising, "rising"},
    {GpioEdge::kFalling, "falling"},
    {GpioEdge::kBoth, "both"},
}};
enum class GpioBias : std::uint8_t { kAsIs, kDisabled, kPullUp, kPullDown };

std::string_view to_string(GpioEdge edge) noexcept;
/// "rising", "falling" or "both".
std::optional<GpioEdge> parse_gpio_edge(std::string_view text) noexcept;

/// An output we drive: the FSYNC strobe.
class GpioOutputLine {
 public:
  virtual ~GpioOutputLine() = default;
  /// Drives the line. False when the kernel refused; the level is then unknown.
  virtual bool set(bool high) noexcept = 0;
  /// "line 17 on gpiochip0", for messages.
  [[nodiscard]] virtual std::string describe() const = 0;
};

struct GpioEdgeEvent {
  MonoNs t_ns = 0;  ///< CLOCK_MONOTONIC time the kernel stamped the edge with
  bool rising = true;
};

enum class GpioWaitResult : std::uint8_t { kEdge, kTimeout, kInterrupted, kError };

/// An input whose edges we are told about, each with the kernel's timestamp.
class GpioEdgeInput {
 public:
  virtual ~GpioEdgeInput() = default;
  /// Waits at most timeout_ns (0 only polls) for the next edge. Edges that
  /// arrived while nobody waited are returned first, oldest first.
  virtual GpioWaitResult wait(GpioEdgeEvent& out, MonoNs timeout_ns) noexcept = 0;
  /// Thread-safe: the current wait() and every later one return kInterrupted.
  virtual void interrupt() noexcept = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

/// The backend chosen at configure time. Both throw GpioLineError (gpio_errors.hpp)
/// when the chip or the line is missing, not accessible, or held by another consumer.
std::unique_ptr<GpioOutputLine> open_gpio_output(const GpioLineSpec& spec,
                                                 bool initial_high = false);
std::unique_ptr<GpioEdgeInput> open_gpio_edge_input(const GpioLineSpec& spec, GpioEdge edge,
                                                    GpioBias bias = GpioBias::kAsIs);
/// "libgpiod 1.6.3" or "libgpiod 2.2.1", for the start-up log.
std::string_view gpio_backend_name() noexcept;

}  // namespace omega
