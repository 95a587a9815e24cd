// libFuzzer target: a recording file as omegactl replay reads it, a pair
// recording or a stream recording (its pairs made by the FIFO alignment).
// The reader returns rows or throws RecordingError naming the line; any
// other exception escapes and is reported as a crash.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "recording/format.hpp"
#include "recording/reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The reader takes a path: an anonymous file, named through /proc.
  const int fd = memfd_create("recording", MFD_CLOEXEC);
  if (fd < 0) return 0;
  std::size_t written = 0;
  while (written < size) {
    const ssize_t n = write(fd, data + written, size - written);
    if (n <= 0) break;
    written += static_cast<std::size_t>(n);
  }
  try {
    const auto reader = omega::recording::open_recording("/proc/self/fd/" + std::to_string(fd));
    omega::recording::RecordedPair row;
    while (reader->next(row)) {
    }
  } catch (const omega::recording::RecordingError&) {
  }
  close(fd);
  return 0;
}
