// One owner for a file descriptor: closed when the owner goes, moved, never
// copied. Every device node, socket, eventfd, signalfd and file the project
// opens is held in one, so no path through an error leaks or double-closes.
//
// close() is for the places where a failed close means lost data (a file
// being written): it says so through its result; the destructor cannot.
#pragma once

#include <unistd.h>

#include <utility>

namespace omega {

class UniqueFd {
 public:
  UniqueFd() noexcept = default;
  /// Takes ownership of `fd` (-1 or any negative value: owns nothing).
  explicit UniqueFd(int fd) noexcept : fd_(fd < 0 ? -1 : fd) {}
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  UniqueFd(UniqueFd&& other) noexcept : fd_(other.release()) {}
  UniqueFd& operator=(UniqueFd&& other) noexcept {
    if (this != &other) reset(other.release());
    return *this;
  }
  ~UniqueFd() { reset(); }

  [[nodiscard]] int get() const noexcept { return fd_; }
  [[nodiscard]] bool valid() const noexcept { return fd_ >= 0; }
  explicit operator bool() const noexcept { return valid(); }

  /// Gives the descriptor up without closing it.
  [[nodiscard]] int release() noexcept { return std::exchange(fd_, -1); }

  /// Closes what it holds (its error is not reported) and owns `fd` instead.
  void reset(int fd = -1) noexcept {
    const int old = std::exchange(fd_, fd < 0 ? -1 : fd);
    if (old >= 0) ::close(old);
  }

  /// Closes now and reports close(2)'s result: 0, or -1 with errno set.
  /// Owns nothing afterwards, whatever the result (Linux frees the
  /// descriptor even when close fails, so it must never be closed again).
  int close() noexcept {
    const int old = std::exchange(fd_, -1);
    return old >= 0 ? ::close(old) : 0;
  }

 private:
  int fd_ = -1;
};

}  // namespace omega
