#include "gpio/trigger.hpp"

#include "gpio/gpio_line.hpp"
#include "gpio/trigger_modes.hpp"

namespace omega {

std::string_view to_string(TriggerMode mode) noexcept {
  return name_in<TriggerMode>(kTriggerModeNames, mode);
}

std::optional<TriggerMode> parse_trigger_mode(std::string_view text) noexcept {
  return value_in<TriggerMode>(kTriggerModeNames, text);
}

std::string_view to_string(GpioEdge edge) noexcept {
  return name_in<GpioEdge>(kGpioEdgeNames, edge);
}

std::optional<GpioEdge> parse_gpio_edge(std::string_view text) noexcept {
  return value_in<GpioEdge>(kGpioEdgeNames, text);
}

}  // namespace omega
