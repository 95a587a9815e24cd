// The listening socket: systemd's (socket activation) when it passed one,
// otherwise our own at the configured path, with a stale socket removed and a
// live omegad on it refused.
#pragma once

#include <sys/types.h>

#include <stdexcept>
#include <string>

#include "posix/unique_fd.hpp"

namespace omega::service {

/// Thrown with a message that names the path, the problem and the fix.
class SocketError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ListenSocket {
 public:
  /// Uses the first socket passed by systemd (sd_listen_fds) if any; else
  /// creates `path` with `mode` (and `group` if not empty).
  static ListenSocket open(const std::string& path, mode_t mode, const std::string& group);
  /// Always creates `path` itself (tests; no systemd look-up).
  static ListenSocket create(const std::string& path, mode_t mode, const std::string& group);

  ListenSocket(ListenSocket&& other) noexcept;
  ListenSocket& operator=(ListenSocket&&) = delete;
  ~ListenSocket();

  /// Hands the descriptor over (the server closes it); the path stays ours.
  int release_fd() noexcept;
  [[nodiscard]] bool activated() const noexcept { return activated_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// True when a stale socket file was found and removed.
  [[nodiscard]] bool removed_stale() const noexcept { return removed_stale_; }

 private:
  ListenSocket() = default;

  UniqueFd fd_;
  std::string path_;
  bool activated_ = false;  ///< systemd owns the path: never unlink it
  bool removed_stale_ = false;
};

}  // namespace omega::service
