#include "gpio/trigger.hpp"

#include "gpio/gpio_line.hpp"
#include "gpio/trigger_modes.hpp"

namespace omega {

std::string_view to_string(TriggerMode mode) noexcept {
  switch (mode) {
    case TriggerMode::kGpioOut: return "gpio-out";
    case TriggerMode::kGpioIn: return "gpio-in";
    case TriggerMode::kTimer: return "timer";
  }
  return "unknown";
}

std::optional<TriggerMode> parse_trigger_mode(std::string_view text) noexcept {
  for (const TriggerMode mode :
       {TriggerMode::kGpioOut, TriggerMode::kGpioIn, TriggerMode::kTimer}) {
    if (text == to_string(mode)) return mode;
  }
  return std::nullopt;
}

std::string_view to_string(GpioEdge edge) noexcept {
  switch (edge) {
    case GpioEdge::kRising: return "rising";
    case GpioEdge::kFalling: return "falling";
    case GpioEdge::kBoth: return "both";
  }
  return "unknown";
}

std::optional<GpioEdge> parse_gpio_edge(std::string_view text) noexcept {
  for (const GpioEdge edge : {GpioEdge::kRising, GpioEdge::kFalling, GpioEdge::kBoth}) {
    if (text == to_string(edge)) return edge;
  }
  return std::nullopt;
}

}  // namespace omega
