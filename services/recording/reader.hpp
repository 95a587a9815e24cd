// Reads a recording row by row, so an hour at 1 kHz never has to fit in
// memory. A last line without its newline is what a crash leaves behind:
// it is ignored (and counted), never an error. Anything else that does not
// parse is an error naming the file and line.
#pragma once

#include <fstream>
#include <string>

#include "recording/format.hpp"

namespace omega::recording {

class RecordingReader {
 public:
  /// Opens `path` and reads its header. Throws RecordingError.
  explicit RecordingReader(const std::string& path);

  [[nodiscard]] const RecordingHeader& header() const noexcept { return header_; }
  [[nodiscard]] bool has_reference() const noexcept { return with_reference_; }
  /// The next whole row; false at the end. Throws RecordingError on a bad row.
  bool next(RecordedPair& row);
  /// True when the file ended in a partial line (ignored).
  [[nodiscard]] bool truncated() const noexcept { return truncated_; }
  [[nodiscard]] std::uint64_t rows() const noexcept { return rows_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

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
