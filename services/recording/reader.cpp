#include "recording/reader.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>

namespace omega::recording {

RecordingReader::RecordingReader(const std::string& path) : path_(path), in_(path) {
  if (!in_) {
    throw RecordingError(
        fmt::format("cannot open {}: {}; check the path", path, std::strerror(errno)));
  }
  // The header is whole or the file is not a recording: a header cut short
  // by a crash (written and synced first, so rare) is an error too.
  if (!std::getline(in_, line_) || in_.eof()) {
    throw RecordingError(
        fmt::format("{}: empty or cut off in its first line; not a recording", path));
  }
  line_number_ = 1;
  if (line_.rfind(kMagic, 0) != 0) {
    throw RecordingError(fmt::format(
        "{}:1: does not start with \"{}N\"; this is not an omega recording (make one with "
        "omegactl record or omegactl simulate)",
        path, kMagic));
  }
  const std::string version = line_.substr(kMagic.size());
  if (version != std::to_string(kFormatVersion)) {
    throw RecordingError(fmt::format(
        "{}:1: format version {} is not supported; this omegactl reads version {} (use the "
        "omegactl that wrote it)",
        path, version, kFormatVersion));
  }
  while (true) {
    if (!std::getline(in_, line_) || in_.eof()) {
      throw RecordingError(fmt::format("{}: ends inside its header; no column line", path));
    }
    ++line_number_;
    if (!line_.empty() && line_.front() == '#') {
      parse_header_line(line_, header_, where());
      continue;
    }
    with_reference_ = parse_column_line(line_, header_, where());
    break;
  }
}

std::string RecordingReader::where() const {
  return fmt::format("{}:{}", path_, line_number_);
}

bool RecordingReader::next(RecordedPair& row) {
  while (std::getline(in_, line_)) {
    ++line_number_;
    if (in_.eof()) {
      // No newline: the writer was stopped in the middle of this line.
      truncated_ = !line_.empty();
      return false;
    }
    if (line_.empty()) continue;
    row = parse_row(line_, with_reference_, where());
    ++rows_;
    return true;
  }
  return false;
}

}  // namespace omega::recording
