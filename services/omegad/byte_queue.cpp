#include "omegad/byte_queue.hpp"

#include <sys/socket.h>
#include <sys/uio.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace omega::service {

void ByteQueue::grow(std::size_t needed) {
  std::size_t size = std::max<std::size_t>(ring_.size(), 4096);
  while (size < needed) size *= 2;
  size = std::min(size, capacity_);
  std::vector<char> bigger(size);
  // Unwrap into the new storage, oldest byte first. An empty ring may have
  // no storage at all, and memcpy from a null pointer is undefined even for
  // zero bytes.
  if (size_ > 0) {
    const std::size_t first = std::min(size_, ring_.size() - head_);
    std::memcpy(bigger.data(), ring_.data() + head_, first);
    std::memcpy(bigger.data() + first, ring_.data(), size_ - first);
  }
  ring_.swap(bigger);
  head_ = 0;
}

bool ByteQueue::push(std::string_view message) {
  if (message.size() > free_space()) return false;
  if (message.empty()) return true;
  if (size_ + message.size() > ring_.size()) grow(size_ + message.size());
  const std::size_t tail = (head_ + size_) % ring_.size();
  const std::size_t first = std::min(message.size(), ring_.size() - tail);
  std::memcpy(ring_.data() + tail, message.data(), first);
  if (first < message.size()) {
    std::memcpy(ring_.data(), message.data() + first, message.size() - first);
  }
  size_ += message.size();
  return true;
}

ssize_t ByteQueue::flush_to(int fd) {
  ssize_t total = 0;
  while (size_ > 0) {
    const std::size_t first = std::min(size_, ring_.size() - head_);
    iovec parts[2] = {{ring_.data() + head_, first}, {ring_.data(), size_ - first}};
    msghdr msg{};
    msg.msg_iov = parts;
    msg.msg_iovlen = size_ > first ? 2 : 1;
    const ssize_t n = sendmsg(fd, &msg, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) return total;
      return -1;
    }
    const auto sent = static_cast<std::size_t>(n);
    head_ = (head_ + sent) % ring_.size();
    size_ -= sent;
    total += n;
    if (size_ == 0) head_ = 0;
  }
  return total;
}

}  // namespace omega::service
