// Names of the trigger modes and edges as they appear in the configuration.
#pragma once

#include <optional>
#include <string_view>

#include "gpio/trigger.hpp"

namespace omega {

/// "gpio-out", "gpio-in" or "timer" (to_string(TriggerMode) in trigger.hpp is the inverse).
std::optional<TriggerMode> parse_trigger_mode(std::string_view text) noexcept;

}  // namespace omega
