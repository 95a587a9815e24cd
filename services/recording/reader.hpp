// Reads a recording row by row, so an hour at 1 kHz never has to fit in
// memory. A last line without its newline is what a crash leaves behind:
// it is ignored (and counted), never an error. Anything else that does not
// parse is an error naming the file and line.
#pragma once

#include <cstdint>
#include <fstream>
#include <memory>
#include <string>

#include "recording/format.hpp"

namespace omega::recording {

/// The pairs of a recording, one at a time, whatever kept them: a pair
/// recording holds them as rows, a stream recording (streams.hpp) holds the
/// FIFO streams they are made from.
class PairReader {
 public:
  virtual ~PairReader() = default;
  /// The pipeline's settings and the calibration the pairs were estimated with.
  [[nodiscard]] virtual const RecordingHeader& header() const noexcept = 0;
  [[nodiscard]] virtual bool has_reference() const noexcept = 0;
  /// The next pair; false at the end. Throws RecordingError on a bad line.
  virtual bool next(RecordedPair& row) = 0;
  /// True when the file ended in a partial line (ignored).
  [[nodiscard]] virtual bool truncated() const noexcept = 0;
  [[nodiscard]] virtual std::uint64_t rows() const noexcept = 0;
  [[nodiscard]] virtual const std::string& path() const noexcept = 0;
};

/// A pair recording or a stream recording, told apart by their first line.
/// Throws RecordingError naming the file, the problem and the fix.
[[nodiscard]] std::unique_ptr<PairReader> open_recording(const std::string& path);

class RecordingReader final : public PairReader {
 public:
  /// Opens `path` and reads its header. Throws RecordingError.
  explicit RecordingReader(const std::string& path);

  [[nodiscard]] const RecordingHeader& header() const noexcept override { return header_; }
  [[nodiscard]] bool has_reference() const noexcept override { return with_reference_; }
  bool next(RecordedPair& row) override;
  [[nodiscard]] bool truncated() const noexcept override { return truncated_; }
  [[nodiscard]] std::uint64_t rows() const noexcept override { return rows_; }
  [[nodiscard]] const std::string& path() const noexcept override { return path_; }

 private:
  std::string where() const;

  std::string path_;
  std::ifstream in_;
  RecordingHeader header_;
  bool with_reference_ = false;
  bool truncated_ = false;
  std::uint64_t line_number_ = 0;
  std::uint64_t rows_ = 0;
  std::string line_;
};

}  // namespace omega::recording
