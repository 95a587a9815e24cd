// libFuzzer target: one line as a client may read it from the socket.
// protocol::decode must answer every input with a message or a DecodeError,
// never another exception or a crash; and what it accepted must encode to a
// line that decodes again to the same message.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>

#include "protocol/messages.hpp"

namespace {

using namespace omega::protocol;

/// The message written again, for the classes a client can also write.
std::string reencoded(const Message& message) {
  if (const auto* m = std::get_if<Version>(&message)) return encode(*m);
  if (const auto* m = std::get_if<Status>(&message)) return encode(*m);
  if (const auto* m = std::get_if<Watch>(&message)) return encode(*m);
  if (const auto* m = std::get_if<Reload>(&message)) return encode(*m);
  if (const auto* m = std::get_if<Error>(&message)) return encode(*m);
  return {};
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  Message message;
  try {
    message = decode(line);
  } catch (const DecodeError&) {
    return 0;
  }
  const std::string again = reencoded(message);
  if (again.empty()) return 0;
  // Invalid UTF-8 in a string is replaced on the way out, so compare the
  // second round with the first, not with the input.
  const std::string twice = reencoded(decode(again));
  if (twice != again) __builtin_trap();
  return 0;
}
