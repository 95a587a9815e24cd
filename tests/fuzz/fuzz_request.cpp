// libFuzzer target: one request line as a client may send it. parse_request
// must answer every input with a request or an error, never throw or crash.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "omegad/protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  const omega::service::RequestParse parsed = omega::service::parse_request(line, 200.0);
  // Exactly one of the two: a request, or an error that says why.
  if (parsed.request.has_value() == !parsed.error.empty()) __builtin_trap();
  return 0;
}
