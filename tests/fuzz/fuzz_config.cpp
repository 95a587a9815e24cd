// libFuzzer target: omegad's configuration file. parse_config reports every
// problem as an error naming file, line and key; it must never throw.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "omegad/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const omega::service::ConfigResult result = omega::service::parse_config(text, "fuzz.toml");
  // A configuration, or at least one error: never neither.
  if (!result.config.has_value() && result.errors.empty()) __builtin_trap();
  return 0;
}
