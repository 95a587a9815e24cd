// Writes a recording so that a crash or a power loss costs at most the last
// second of pairs and never leaves a corrupt file: rows are buffered, and
// every second of tick time (or every kFlushBytes) the buffer is written
// and fdatasync'ed. What is on the disk is always whole lines, except at
// worst a torn last line, which the reader ignores.
#pragma once

#include <string>
#include <string_view>

#include "posix/unique_fd.hpp"
#include "recording/format.hpp"

namespace omega::recording {

/// Now in UTC, ISO 8601 to the second: a header's created_utc.
[[nodiscard]] std::string current_utc();

class RecordingWriter {
 public:
  static constexpr std::size_t kFlushBytes = 1u << 20;

  /// Creates `path` and writes the header to the disk. Refuses an existing
  /// file unless `overwrite` (a recording is never lost by a typo). Throws
  /// RecordingError naming the file, the problem and the fix.
  RecordingWriter(const std::string& path, const RecordingHeader& header, bool overwrite,
                  double flush_period_s = 1.0);
  /// The same for a file of another layout (a stream recording):
  /// `header_text` is written as it is, then lines go in with append_lines().
  RecordingWriter(const std::string& path, const std::string& header_text, bool overwrite,
                  double flush_period_s = 1.0);
  /// Flushes; errors there are lost, so call close() to see them.
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  /// Adds one row; flushes when flush_period_s of tick time has passed since
  /// the last flush. Throws RecordingError when the disk refuses the data.
  void append(const RecordedPair& row);
  /// Adds whole lines (each ended by '\n') that end at `tick_ns`; flushes as
  /// append() does.
  void append_lines(std::string_view lines, MonoNs tick_ns);
  /// Writes what is buffered and syncs it to the disk.
  void flush();
  /// flush(), then closes; further appends throw.
  void close();

  [[nodiscard]] std::uint64_t rows() const noexcept { return rows_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  void write_all(const std::string& bytes);
  void flush_by(MonoNs tick_ns);

  std::string path_;
  UniqueFd fd_;
  bool with_reference_ = false;
  MonoNs flush_period_ns_;
  MonoNs last_flush_tick_ns_ = 0;
  bool have_flush_tick_ = false;
  std::string buffer_;
  std::uint64_t rows_ = 0;
};

}  // namespace omega::recording
