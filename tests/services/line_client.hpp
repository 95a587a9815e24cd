// A minimal test client for the daemon's socket: connect, send, read lines
// with a deadline. Deliberately independent of omegactl's code, so the tests
// check the protocol rather than one client's reading of it.
#pragma once

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>

namespace omega::test {

class LineClient {
 public:
  LineClient() = default;
  explicit LineClient(const std::string& path) { connect(path); }
  ~LineClient() { close(); }
  LineClient(LineClient&& other) noexcept
      : fd_(std::exchange(other.fd_, -1)), buffer_(std::move(other.buffer_)), eof_(other.eof_) {}
  LineClient& operator=(LineClient&& other) noexcept {
    close();
    fd_ = std::exchange(other.fd_, -1);
    buffer_ = std::move(other.buffer_);
    eof_ = other.eof_;
    return *this;
  }

  bool connect(const std::string& path) {
    close();
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
      close();
      return false;
    }
    return true;
  }

  [[nodiscard]] bool connected() const { return fd_ >= 0; }
  [[nodiscard]] int fd() const { return fd_; }

  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    buffer_.clear();
    eof_ = false;
  }

  bool send(std::string_view text) {
    while (!text.empty()) {
      const ssize_t n = ::send(fd_, text.data(), text.size(), MSG_NOSIGNAL);
      if (n < 0) {
        if (errno == EINTR) continue;
        return false;
      }
      text.remove_prefix(static_cast<std::size_t>(n));
    }
    return true;
  }

  /// The next line without its newline; nullopt on timeout or end of stream.
  std::optional<std::string> read_line(int timeout_ms = 2000) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const std::size_t newline = buffer_.find('\n');
      if (newline != std::string::npos) {
        std::string line = buffer_.substr(0, newline);
        buffer_.erase(0, newline + 1);
        return line;
      }
      if (fd_ < 0) return std::nullopt;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      // Poll at least once, so a zero timeout still takes what has arrived.
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(std::max<long>(0, left.count()))) <= 0) {
        if (left.count() <= 0) return std::nullopt;
        continue;
      }
      char chunk[65536];
      const ssize_t n = ::read(fd_, chunk, sizeof chunk);
      if (n <= 0) {
        eof_ = true;
        return std::nullopt;
      }
      buffer_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  /// The next line parsed as JSON; a null json on timeout, end of stream or bad JSON.
  nlohmann::json read_json(int timeout_ms = 2000) {
    const auto line = read_line(timeout_ms);
    if (!line) return nullptr;
    return nlohmann::json::parse(*line, nullptr, false);
  }

  /// The next message of a class, skipping others (e.g. OMEGA while waiting for STATUS).
  nlohmann::json read_class(std::string_view cls, int timeout_ms = 2000) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return nullptr;
      nlohmann::json message = read_json(static_cast<int>(left.count()));
      if (message.is_null() || message.is_discarded()) return nullptr;
      if (message.value("class", "") == cls) return message;
    }
  }

  /// Sends one request line and returns the reply of class `cls`.
  nlohmann::json request(std::string_view line, std::string_view cls, int timeout_ms = 2000) {
    send(std::string(line) + "\n");
    return read_class(cls, timeout_ms);
  }

  /// True when the server closed the connection (reads EOF within the timeout).
  bool closed_by_peer(int timeout_ms = 2000) {
    while (!eof_) {
      if (!read_line(timeout_ms) && !eof_) return false;
    }
    return true;
  }

 private:
  int fd_ = -1;
  std::string buffer_;
  bool eof_ = false;
};

}  // namespace omega::test
