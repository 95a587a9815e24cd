#include "omegad/stream_recorder.hpp"

#include <fmt/format.h>

#include "recording/streams.hpp"

namespace omega::service {

StreamRecorder::StreamRecorder(const std::string& path, const std::string& header_text)
    : path_(path), ring_(kCapacity) {
  writer_.emplace(path, header_text, false);
  text_.reserve(1u << 16);
}

bool StreamRecorder::room_for(std::size_t n) noexcept {
  if (overflowed_.load(std::memory_order_relaxed)) return false;
  const std::uint64_t used =
      written_.load(std::memory_order_relaxed) - read_.load(std::memory_order_acquire);
  if (used + n <= kCapacity) return true;
  // Once an event is lost no later one may be kept: a replay would align
  // the streams across the hole and make pairs the daemon never made.
  overflowed_.store(true, std::memory_order_release);
  return false;
}

void StreamRecorder::push_times(Kind kind, MonoNs a_ns, MonoNs b_ns) noexcept {
  if (!room_for(1)) return;
  const std::uint64_t w = written_.load(std::memory_order_relaxed);
  Event& e = slot(w);
  e.kind = kind;
  e.a_ns = a_ns;
  e.b_ns = b_ns;
  written_.store(w + 1, std::memory_order_release);
}

void StreamRecorder::strobe(MonoNs low_ns, MonoNs high_ns) noexcept {
  push_times(Kind::kStrobe, low_ns, high_ns);
}

void StreamRecorder::batch(const FifoBatch& batch) noexcept {
  if (!room_for(1 + batch.frames.size())) return;
  const std::uint64_t w = written_.load(std::memory_order_relaxed);
  Event& head = slot(w);
  head.kind = Kind::kBatch;
  head.chip = static_cast<std::uint8_t>(batch.chip);
  head.restarted = batch.restarted;
  head.a_ns = batch.counted_ns;
  head.frames_left = static_cast<std::uint32_t>(batch.frames_left);
  head.frames = static_cast<std::uint32_t>(batch.frames.size());
  for (std::size_t i = 0; i < batch.frames.size(); ++i) {
    Event& e = slot(w + 1 + i);
    e.kind = Kind::kFrame;
    e.frame = batch.frames[i];
  }
  // The head and its frames become visible together.
  written_.store(w + 1 + batch.frames.size(), std::memory_order_release);
}

void StreamRecorder::read_done(const std::array<MonoNs, 2>& drained_ns) noexcept {
  push_times(Kind::kRead, drained_ns[0], drained_ns[1]);
}

bool StreamRecorder::drain() {
  if (!writer_) return false;
  const std::uint64_t end_index = written_.load(std::memory_order_acquire);
  std::uint64_t r = read_.load(std::memory_order_relaxed);
  text_.clear();
  try {
    for (; r < end_index; ++r) {
      const Event& e = slot(r);
      switch (e.kind) {
        case Kind::kStrobe:
          recording::append_strobe(text_, e.a_ns, e.b_ns);
          last_ns_ = e.b_ns;
          break;
        case Kind::kBatch:
          recording::append_batch_head(text_, e.chip, e.restarted, e.a_ns, e.frames_left, e.frames);
          last_ns_ = e.a_ns;
          break;
        case Kind::kFrame: recording::append_frame(text_, e.frame); break;
        case Kind::kRead: recording::append_read_done(text_, {e.a_ns, e.b_ns}); break;
      }
      if (e.kind != Kind::kFrame) ++events_;
      if (text_.size() >= (1u << 16)) {
        read_.store(r + 1, std::memory_order_release);
        writer_->append_lines(text_, last_ns_);
        text_.clear();
      }
    }
    read_.store(r, std::memory_order_release);
    if (!text_.empty()) writer_->append_lines(text_, last_ns_);
  } catch (const recording::RecordingError& error) {
    end(error.what());
    return false;
  }
  if (overflowed_.load(std::memory_order_acquire) &&
      read_.load(std::memory_order_relaxed) == written_.load(std::memory_order_acquire)) {
    end(
        fmt::format("the stream recording fell {} events behind the sampling thread (the disk "
                    "kept its writer waiting); it ends there, whole, and the pair recording "
                    "goes on",
                    kCapacity));
    return false;
  }
  return true;
}

void StreamRecorder::close() {
  if (!writer_) return;
  drain();
  if (writer_) {
    writer_->close();
    writer_.reset();
  }
}

void StreamRecorder::end(const std::string& why) {
  error_ = why;
  if (!writer_) return;
  try {
    writer_->close();
  } catch (const recording::RecordingError&) {  // NOLINT(bugprone-empty-catch): `why` is the news
  }
  writer_.reset();
}

}  // namespace omega::service
