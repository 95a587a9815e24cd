#include "recording/writer.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

namespace omega::recording {

std::string current_utc() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z", utc.tm_year + 1900, utc.tm_mon + 1,
                     utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec);
}

RecordingWriter::RecordingWriter(const std::string& path, const RecordingHeader& header,
                                 bool overwrite, double flush_period_s)
    : RecordingWriter(path, format_header(header), overwrite, flush_period_s) {
  with_reference_ = header.reference != ReferenceSource::kNone;
}

RecordingWriter::RecordingWriter(const std::string& path, const std::string& header_text,
                                 bool overwrite, double flush_period_s)
    : path_(path), flush_period_ns_(static_cast<MonoNs>(std::llround(flush_period_s * 1e9))) {
  const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (overwrite ? O_TRUNC : O_EXCL);
  fd_.reset(::open(path.c_str(), flags, 0644));
  if (!fd_) {
    const int error = errno;
    if (error == EEXIST) {
      throw RecordingError(fmt::format(
          "{} already exists; choose another name, or pass --force to overwrite it", path));
    }
    throw RecordingError(
        fmt::format("cannot create {}: {}; check the directory exists and is "
                    "writable",
                    path, std::strerror(error)));
  }
  buffer_.reserve(kFlushBytes + 4096);
  buffer_ = header_text;
  flush();
}

RecordingWriter::~RecordingWriter() {
  try {
    close();
  } catch (const RecordingError&) {  // NOLINT(bugprone-empty-catch): close() reports it
  }
}

void RecordingWriter::append(const RecordedPair& row) {
  if (!fd_) throw RecordingError(fmt::format("{} is closed; nothing more can be added", path_));
  append_row(buffer_, row, with_reference_);
  ++rows_;
  flush_by(row.pair.tick_ns);
}

void RecordingWriter::append_lines(std::string_view lines, MonoNs tick_ns) {
  if (!fd_) throw RecordingError(fmt::format("{} is closed; nothing more can be added", path_));
  buffer_ += lines;
  flush_by(tick_ns);
}

void RecordingWriter::flush_by(MonoNs tick) {
  if (!have_flush_tick_) {
    last_flush_tick_ns_ = tick;
    have_flush_tick_ = true;
  }
  if (tick - last_flush_tick_ns_ >= flush_period_ns_ || buffer_.size() >= kFlushBytes) {
    flush();
    last_flush_tick_ns_ = tick;
  }
}

void RecordingWriter::write_all(const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int error = errno;
      // Never write again: a later attempt, once the disk had room, would
      // write this buffer from its start after the part already on the disk
      // and leave a broken line in the middle of the file. Closed now, the
      // file ends at most in one cut line, which the reader ignores.
      fd_.reset();
      buffer_.clear();
      throw RecordingError(fmt::format(
          "writing {} failed: {}; the rows written before are intact (free space on that disk, "
          "or record elsewhere)",
          path_, std::strerror(error)));
    }
    done += static_cast<std::size_t>(n);
  }
}

void RecordingWriter::flush() {
  if (!fd_) return;
  if (!buffer_.empty()) {
    write_all(buffer_);
    buffer_.clear();
  }
  if (::fdatasync(fd_.get()) != 0 && errno != EINVAL && errno != EROFS) {
    throw RecordingError(
        fmt::format("syncing {} to its disk failed: {}", path_, std::strerror(errno)));
  }
}

void RecordingWriter::close() {
  if (!fd_) return;
  try {
    flush();
  } catch (...) {
    fd_.reset();
    throw;
  }
  if (fd_.close() != 0) {
    throw RecordingError(fmt::format("closing {} failed: {}", path_, std::strerror(errno)));
  }
}

}  // namespace omega::recording
