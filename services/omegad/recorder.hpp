// The daemon's own recording ([record] in the configuration): a thread that
// drains the Publisher with its own cursor, from the very first pair, and
// writes every pair to a recording (docs/recording.md) that omegactl replay
// turns back into the same estimates, bit for bit.
//
// The sampling thread never waits for it: a recorder that falls a whole
// ring behind (a disk stalled for seconds) loses the oldest pairs, counts
// them and says so. A calibration reload starts a new file, because a
// recording's header holds one calibration. A disk that refuses data ends
// the recording with an error in the log and in STATUS; the daemon runs on.
//
// In FIFO mode a stream recording (stream_recorder.hpp) goes beside the
// first file, named after it (run.csv: run.streams.csv): the two chips' own
// samples, tags and times, from which replay aligns the pairs again. It
// spans the whole run; a calibration reload does not split it.
#pragma once

#include <spdlog/logger.h>

#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "omegad/calibration_file.hpp"
#include "omegad/config.hpp"
#include "omegad/publisher.hpp"
#include "omegad/stream_recorder.hpp"
#include "recording/writer.hpp"

namespace omega::service {

/// The header of a recording of this daemon's pairs: the pipeline's settings
/// as the daemon builds them from `config`, and the calibration in effect
/// (`set` null: none applied). omegactl record writes the same header from
/// STATUS (protocol/pipeline_json.hpp).
[[nodiscard]] recording::RecordingHeader recording_header(const Config& config,
                                                          const CalibrationIdentity& identity,
                                                          const CalibrationSet* set,
                                                          std::string source,
                                                          recording::ReferenceSource reference);

/// One published pair back into the pair the pipeline saw, and its reference.
[[nodiscard]] recording::RecordedPair recorded_pair(const PublishedSample& sample,
                                                    const recording::RecordingHeader& header);

/// What [record] reference resolves to for this configuration.
[[nodiscard]] recording::ReferenceSource record_reference(const Config& config);

/// record.file with its strftime conversions expanded for `utc_seconds`,
/// and "-2", "-3", ... added before the extension while that file exists.
[[nodiscard]] std::string expand_record_path(const std::string& pattern, std::int64_t utc_seconds);

struct RecorderStatus {
  bool active = false;      ///< writing now
  std::string file;         ///< the file being (or last) written
  std::uint64_t files = 0;  ///< files started, one more per calibration reload
  std::uint64_t rows = 0;   ///< pairs written, over all files
  std::uint64_t lost = 0;   ///< pairs overwritten in the ring before the recorder read them
  std::string error;        ///< why recording stopped early; empty while all is well
  struct Streams {
    bool active = false;
    std::string file;
    std::uint64_t events = 0;  ///< strobes, drains and reads written
    std::string error;         ///< why it ended early; empty while all is well
  };
  std::optional<Streams> streams;  ///< FIFO mode only
};

/// The stream recording's file beside the pair recording `pair_path`:
/// ".streams" before its extension.
[[nodiscard]] std::string streams_path(const std::string& pair_path);

class Recorder {
 public:
  /// Creates the first file (throws recording::RecordingError when it cannot:
  /// start-up reports it) with `identity`/`set` as generation 0's calibration.
  /// `fifo_alignment` (FIFO mode; null otherwise) starts a stream recording too.
  Recorder(const Config& config, const Publisher& publisher, std::string release,
           const CalibrationIdentity& identity, const CalibrationSet* set,
           std::shared_ptr<spdlog::logger> log, const AlignmentConfig* fifo_alignment = nullptr);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  void start();
  /// Writes every pair published so far, closes the file and joins. Call
  /// after the sampling thread has stopped, so nothing is left behind.
  void stop();

  /// Server thread, before the sampler is given the same generation: the
  /// calibration that pairs of `generation` are estimated with.
  void calibration_posted(std::uint64_t generation, const CalibrationIdentity& identity,
                          const CalibrationSet& set);

  [[nodiscard]] RecorderStatus status() const;
  /// What the FIFO acquisition gives its inputs to (null: no stream recording).
  [[nodiscard]] FifoStreamObserver* stream_observer() noexcept { return streams_.get(); }

 private:
  void run();
  void drain();
  void write(const PublishedSample& sample);
  void open_file(std::uint32_t generation);
  void drain_streams();
  void fail(const std::string& message);

  const Config& config_;
  const Publisher& publisher_;
  std::string release_;
  std::shared_ptr<spdlog::logger> log_;
  recording::ReferenceSource reference_;

  mutable std::mutex mutex_;  ///< guards status_, headers_ and stopping_
  std::condition_variable wake_;
  bool stopping_ = false;
  RecorderStatus status_;
  std::map<std::uint32_t, recording::RecordingHeader> headers_;  ///< by calibration generation

  // Recorder thread only (and the constructor, before it starts).
  std::optional<recording::RecordingWriter> writer_;
  std::unique_ptr<StreamRecorder> streams_;
  std::uint32_t generation_ = 0;
  recording::RecordingHeader header_;  ///< the current file's
  std::uint64_t cursor_ = 0;
  bool failed_ = false;
  std::thread thread_;
};

}  // namespace omega::service
