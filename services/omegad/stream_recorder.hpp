// The FIFO mode's stream recording (recording/streams.hpp): every input the
// acquisition's FifoPairing takes, caught on the sampling thread into a ring
// it never waits on, and written to its file by the recorder's thread.
//
// A stream with a hole cannot be aligned again as it was live, so when the
// ring is full (the disk kept the writer away for seconds) the recording
// ends there, whole up to its last event, and says why; the pair recording
// beside it goes on.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "omega/fifo_pairing.hpp"
#include "recording/writer.hpp"

namespace omega::service {

class StreamRecorder final : public FifoStreamObserver {
 public:
  /// Events the ring holds: about 12 s at 1 000 pairs/s.
  static constexpr std::size_t kCapacity = 1u << 15;

  /// Creates `path` with `header_text` (recording::format_streams_header).
  /// Throws recording::RecordingError naming the file and the fix.
  StreamRecorder(const std::string& path, const std::string& header_text);

  // The sampling thread.
  void strobe(MonoNs low_ns, MonoNs high_ns) noexcept override;
  void batch(const FifoBatch& batch) noexcept override;
  void read_done(const std::array<MonoNs, 2>& drained_ns) noexcept override;

  /// The recorder's thread: writes what the ring holds. Returns false once
  /// the recording has ended (the ring overflowed, or the disk refused: see
  /// error()).
  bool drain();
  /// drain(), then syncs and closes the file. Throws recording::RecordingError.
  void close();

  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// Events written to the file so far (the recorder's thread).
  [[nodiscard]] std::uint64_t events() const noexcept { return events_; }
  /// Why the recording ended early; empty while it runs.
  [[nodiscard]] const std::string& error() const noexcept { return error_; }

 private:
  enum class Kind : std::uint8_t { kStrobe, kBatch, kFrame, kRead };
  struct Event {
    Kind kind = Kind::kStrobe;
    bool restarted = false;
    std::uint8_t chip = 0;
    MonoNs a_ns = 0;  ///< strobe low, batch counted_ns, read's first chip
    MonoNs b_ns = 0;  ///< strobe high, read's second chip
    std::uint32_t frames_left = 0;
    std::uint32_t frames = 0;
    FifoFrame frame;
  };
  /// Room for `n` more events; when there is none the stream ends here.
  bool room_for(std::size_t n) noexcept;
  /// A strobe or a read's end: one event of two times.
  void push_times(Kind kind, MonoNs a_ns, MonoNs b_ns) noexcept;
  [[nodiscard]] Event& slot(std::uint64_t index) noexcept { return ring_[index % kCapacity]; }
  void end(const std::string& why);

  std::string path_;
  std::optional<recording::RecordingWriter> writer_;
  std::vector<Event> ring_;
  std::atomic<std::uint64_t> written_{0};  ///< the sampling thread's count
  std::atomic<std::uint64_t> read_{0};     ///< the recorder's
  std::atomic<bool> overflowed_{false};
  // The recorder's thread only.
  std::string text_;
  MonoNs last_ns_ = 0;
  std::uint64_t events_ = 0;
  std::string error_;
};

}  // namespace omega::service
