// The address of a Unix stream socket at a path, for the daemon that binds
// it and the clients that connect to it. Header-only, like unique_fd.hpp.
#pragma once

#include <sys/socket.h>
#include <sys/un.h>

#include <cstddef>
#include <cstring>
#include <optional>
#include <string>

namespace omega {

/// The longest path a sockaddr_un holds (its terminating NUL aside).
inline constexpr std::size_t kMaxUnixSocketPath = sizeof(sockaddr_un{}.sun_path) - 1;

/// The address of `path`, or nothing when the path is too long for one
/// (each caller says so in its own words: the fix differs).
inline std::optional<sockaddr_un> unix_address(const std::string& path) {
  if (path.size() > kMaxUnixSocketPath) return std::nullopt;
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
  return address;
}

}  // namespace omega
