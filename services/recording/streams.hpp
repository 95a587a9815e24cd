// A stream recording (docs/recording.md): what the FIFO acquisition's
// reader gave the aligner, in order (strobe edges, each chip's drains with
// their frames, and the end of each read), after the header a pair
// recording has and the alignment's settings. Replay feeds it to the same
// FifoPairing the daemon ran, so the alignment is redone by the same code
// and gives the live pairs bit for bit; a replay with other alignment
// settings is possible because nothing of the alignment's result is kept.
//
// Rows, one event each (every double in the shortest form that reads back
// to the same bits):
//   S,low_ns,high_ns                           a strobe edge within [low, high]
//   B,chip,restarted,counted_ns,frames_left,n  a drain; its n frames follow
//   F,<7 counts>,<6 SI values>,temp_c,sat,fsync,stale   one frame
//   R,drained_ns_1,drained_ns_2                a read (or a turn of one) ended: pairs are made
#pragma once

#include <array>
#include <cstdint>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "omega/fifo_pairing.hpp"
#include "recording/format.hpp"
#include "recording/reader.hpp"

namespace omega::recording {

inline constexpr int kStreamsFormatVersion = 1;
/// The first line of every stream recording; the version follows it.
inline constexpr std::string_view kStreamsMagic = "# omega-fifo-streams ";

/// The header: the pipeline's (reference is always none: the truth belongs
/// to pairs, which this file does not hold) and the alignment's settings.
[[nodiscard]] std::string format_streams_header(const RecordingHeader& header,
                                                const AlignmentConfig& alignment);
void append_strobe(std::string& out, MonoNs low_ns, MonoNs high_ns);
/// The B line and its frames.
void append_batch(std::string& out, const FifoBatch& batch);
/// The B line alone: `frames` F rows (append_frame) must follow it.
void append_batch_head(std::string& out, std::size_t chip, bool restarted, MonoNs counted_ns,
                       std::size_t frames_left, std::size_t frames);
void append_frame(std::string& out, const FifoFrame& frame);
void append_read_done(std::string& out, const std::array<MonoNs, 2>& drained_ns);

/// Reads a stream recording and makes its pairs through FifoPairing, one
/// read at a time, so an hour at 1 kHz never has to fit in memory. A cut
/// last line, or a drain cut off before its last frame, ends the pairs
/// there (truncated()); anything else that does not parse is an error that
/// names the file and line.
class StreamsReader final : public PairReader {
 public:
  /// Opens `path` and reads its header. Throws RecordingError.
  explicit StreamsReader(const std::string& path);

  [[nodiscard]] const RecordingHeader& header() const noexcept override { return header_; }
  [[nodiscard]] bool has_reference() const noexcept override { return false; }
  bool next(RecordedPair& row) override;
  [[nodiscard]] bool truncated() const noexcept override { return truncated_; }
  /// Pairs made so far.
  [[nodiscard]] std::uint64_t rows() const noexcept override { return rows_; }
  [[nodiscard]] const std::string& path() const noexcept override { return path_; }

  [[nodiscard]] const AlignmentConfig& alignment() const noexcept { return pairing_.config(); }
  [[nodiscard]] AlignmentStatus alignment_status() const noexcept { return pairing_.status(); }
  /// Events read so far (strobes, drains, reads).
  [[nodiscard]] std::uint64_t events() const noexcept { return events_; }

 private:
  [[nodiscard]] std::string where() const;
  /// The next whole line; false at the end (a cut line sets truncated_).
  bool next_line();
  /// Reads and applies one event; false at the end of the file.
  bool next_event();

  // The header is read while pairing_ is built: what it needs comes first.
  std::string path_;
  std::ifstream in_;
  RecordingHeader header_;
  std::uint64_t line_number_ = 0;
  std::string line_;
  FifoPairing pairing_;
  std::vector<FifoFrame> frames_;
  bool truncated_ = false;
  std::uint64_t rows_ = 0;
  std::uint64_t events_ = 0;
};

}  // namespace omega::recording
