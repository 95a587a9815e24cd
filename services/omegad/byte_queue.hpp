// A client's bounded output queue: whole messages in, bytes out to a
// non-blocking socket. A message that does not fit is refused whole, so a
// client never receives half a line.
#pragma once

#include <sys/types.h>
#include <cstddef>
#include <string_view>
#include <vector>

namespace omega::service {

class ByteQueue {
 public:
  /// Storage grows on demand up to `capacity` bytes, so idle clients cost little.
  explicit ByteQueue(std::size_t capacity) : capacity_(capacity) {}

  /// False (and nothing queued) when the message does not fit in what is left.
  bool push(std::string_view message);

  /// Writes as much as the socket takes. Returns the bytes written, or -1 with
  /// errno set on a socket error other than EAGAIN.
  ssize_t flush_to(int fd);

  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  [[nodiscard]] std::size_t free_space() const noexcept { return capacity_ - size_; }

 private:
  void grow(std::size_t needed);

  std::size_t capacity_;
  std::vector<char> ring_;  // ring_.size() <= capacity_
  std::size_t head_ = 0;    // next byte to send
  std::size_t size_ = 0;
};

}  // namespace omega::service
